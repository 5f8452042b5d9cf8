/* lrsm report: sortable tables, reference/technique flip and wipe. No network, no libraries. */
(function () {
  "use strict";

  function cellValue(td) {
    var v = td ? td.getAttribute("data-sort") : null;
    if (v === null || v === "") { return null; }
    var n = Number(v);
    return isNaN(n) ? v : n;
  }

  function compare(x, y, asc) {
    if (x === null && y === null) { return 0; }
    if (x === null) { return 1; }   /* missing values always last */
    if (y === null) { return -1; }
    var r;
    if (typeof x === "number" && typeof y === "number") { r = x - y; }
    else { r = String(x).localeCompare(String(y)); }
    return asc ? r : -r;
  }

  function sortTable(table, index, th) {
    var asc = th.getAttribute("aria-sort") !== "ascending";
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", asc ? "ascending" : "descending");
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) { return compare(cellValue(a.cells[index]), cellValue(b.cells[index]), asc); });
    rows.forEach(function (r) { body.appendChild(r); });
  }

  Array.prototype.forEach.call(document.querySelectorAll("table.sortable"), function (table) {
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th, index) {
      th.tabIndex = 0;
      th.addEventListener("click", function () { sortTable(table, index, th); });
      th.addEventListener("keydown", function (e) { if (e.key === "Enter") { sortTable(table, index, th); } });
    });
  });

  Array.prototype.forEach.call(document.querySelectorAll(".flip"), function (box) {
    var img = box.querySelector(".flip-img");
    var label = box.querySelector(".flip-label");
    var state = "b";
    function show(which) {
      img.src = box.getAttribute(which === "a" ? "data-a" : "data-b");
      img.setAttribute("data-showing", which);
      label.textContent = box.getAttribute(which === "a" ? "data-a-label" : "data-b-label");
    }
    function toggle() { state = state === "a" ? "b" : "a"; show(state); }
    box.querySelector(".flip-btn").addEventListener("click", toggle);
    img.addEventListener("mouseenter", function () { show(state === "a" ? "b" : "a"); });
    img.addEventListener("mouseleave", function () { show(state); });
    document.addEventListener("keydown", function (e) { if (e.key === "f" && !e.ctrlKey && !e.metaKey) { toggle(); } });
  });

  Array.prototype.forEach.call(document.querySelectorAll(".wipe"), function (w) {
    var over = w.querySelector(".wipe-over");
    var range = w.querySelector(".wipe-range");
    function update() { over.style.clipPath = "inset(0 " + (100 - Number(range.value)) + "% 0 0)"; }
    range.addEventListener("input", update);
    update();
  });
})();
