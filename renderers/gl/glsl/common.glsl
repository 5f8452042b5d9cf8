// Shared constants.  Included by every lrsm shader.
const float PI = 3.14159265358979323846;
const float INV_PI = 0.31830988618379067154;
