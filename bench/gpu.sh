#!/usr/bin/env bash
# bench/gpu.sh -- the prepared GPU benchmark of `lrsm bench` (LRSM, RSM, VCT, direct + Mitsuba).
#
#   bench/gpu.sh prepare            HERE (network): build what a device call carries:
#                                     .device/site.tar.xz   moderngl, glcontext, drjit, a slimmed mitsuba
#                                                           (cp312, manylinux x86_64; only the *_rgb variants)
#                                     .device/sponza.tar.xz the Crytek Sponza asset (from ../shared/assets)
#                                     .gl/*.deb             libglvnd EGL/GL loaders (device/README.md recipe)
#                                   and lists .device/ and .gl/ in .git/info/exclude.
#   bench/gpu.sh [--quick] [--out DIR] [--timeout S]
#                                   run. On an NVIDIA machine (nvidia-smi works): unpack the loaders, the
#                                   wheels and Sponza, headless EGL on the NVIDIA driver, Mitsuba cuda_ad_rgb,
#                                   the paper's LRSM configuration (the renderer's defaults) at 1280x720 on
#                                   Sponza and Cornell. Elsewhere (this project's llvmpipe machines): the
#                                   local .venv, Mitsuba llvm_ad_rgb, and with --quick tiny sizes.
#
# Device call (carry the three prepared paths; whole call ~5-7 min on one H100, limit 600 s):
#   run(command="bash bench/gpu.sh", carry=[".device", ".gl"], timeout_s=600)
# Everything goes to --out (default $OUT when set, else reports/bench-gpu-<date>); with $OUT the tables,
# the CSVs, bench.json and a tarball of the whole run folder come back (device tool: <= 8 files).
# First (within COST_TIMEOUT_S) bench/lrsm_cost.py: LRSM's cost knobs (interleave, axis_cutoff,
# gather_scale, the best-quality configuration) against VCT at the paper's 1280x720 on Sponza and
# Cornell -- interleaved frame-time ratios, the work counters (renderers/gl/counters.py) and relMSE vs
# Mitsuba -- into lrsm_cost.md; bench/constant_folding.py (folded vs uniform shader programs) into
# constant_folding.md; then `lrsm bench` (its rows carry the counters too) with the time left.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

# ---- sizes of the two configurations (named here, documented in docs/BENCHMARKS.md) -------------
GPU_SIZES="320x180,640x360,1280x720"    # Cornell resolution series; the paper's frame size last
GPU_SPONZA_SIZES="1280x720"             # Sponza at the paper's frame size
GPU_REPEATS=20                          # GPU frames are milliseconds: many repeats are cheap
GPU_MIN_REPEATS=10
GPU_MITSUBA="cornell:1280x720:64,sponza:1280x720:64"
GPU_EQ=(--eq-size 1280x720 --eq-max-spp 64 --eq-reference-spp 256)   # on Sponza (Cornell without it)
QUICK_SIZES="64x36"                     # --quick: one tiny size (the code path, not the numbers)
QUICK_MITSUBA="cornell:64x36:16,sponza:64x36:4"
QUICK_EQ=(--eq-max-spp 16 --eq-reference-spp 64)
COST_SIZE="1280x720"                    # bench/lrsm_cost.py: the paper's frame size
COST_ROUNDS=5
COST_SPP=256
COST_TIMEOUT_S=150
FOLD_TIMEOUT_S=40                       # bench/constant_folding.py (seconds on a GPU)
QUICK_COST=(--size 64x36 --rounds 1 --spp 16 --scenes cornell)
SITE=/tmp/lrsm-site                     # where the carried wheels are unpacked on the device
ASSETS=/tmp/lrsm-assets                 # where the carried Sponza is unpacked on the device
KEEP_VARIANTS="scalar_rgb llvm_ad_rgb cuda_ad_rgb"

prepare() {
    local stage py=python3
    mkdir -p .device .gl
    for p in /.device/ /.gl/; do
        grep -qxF "$p" .git/info/exclude 2>/dev/null || echo "$p" >> .git/info/exclude
    done
    stage="$(mktemp -d)"
    trap 'rm -rf "$stage"' RETURN
    "$py" -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
        --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_17_x86_64 \
        --platform manylinux2014_x86_64 --platform manylinux1_x86_64 -d "$stage/whl" \
        moderngl==5.13.0 glcontext==3.1.0 mitsuba==3.9.1 drjit==1.5.0
    "$py" -m pip install -q --no-index --no-deps --no-compile --target "$stage/site" \
        --platform manylinux_2_28_x86_64 --python-version 3.12 --implementation cp --only-binary=:all: \
        "$stage"/whl/*.whl
    # slim mitsuba: rgb variants only; no spectral upsampling table, sun/sky data, headers, cmake files
    local m="$stage/site/mitsuba" f keep
    for f in "$m"/scalar_*.so "$m"/llvm_ad_*.so "$m"/cuda_ad_*.so; do
        keep=0
        for v in $KEEP_VARIANTS; do [[ "$(basename "$f")" == "$v".cpython-* ]] && keep=1; done
        [[ $keep == 1 ]] || rm -f "$f"
    done
    rm -rf "$m/data/srgb.coeff" "$m/data/sunsky" "$m/include" "$m/cmake" "$m/pkgconfig" "$m/mitsuba_stubs"
    tar -C "$stage/site" -cf - . | xz -T0 -6 > .device/site.tar.xz
    local sponza
    sponza="$(cd "$ROOT/.." && pwd)/shared/assets/crytek-sponza"
    [[ -n "${LRSM_ASSETS:-}" && -d "$LRSM_ASSETS/crytek-sponza" ]] && sponza="$LRSM_ASSETS/crytek-sponza"
    if [[ -d "$sponza" ]]; then
        tar -C "$(dirname "$sponza")" -cf - crytek-sponza | xz -T0 -6 > .device/sponza.tar.xz
    else
        echo "gpu.sh prepare: Sponza not found at $sponza; the GPU run will benchmark Cornell only" >&2
    fi
    local o='-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/amd64'
    mkdir -p /tmp/amd64/partial
    # shellcheck disable=SC2086
    apt-get $o update -qq
    # shellcheck disable=SC2086
    (cd .gl && apt-get $o download -qq libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2)
    du -ch .device/* .gl/* | tail -n 1 | sed 's/^/gpu.sh prepare: carried size /'
}

QUICK=0
OUTDIR=""
TIMEOUT_S=540                           # whole run: lrsm_cost first, `lrsm bench` gets the rest
if [[ "${1:-}" == "prepare" ]]; then
    prepare
    exit 0
fi
while [[ $# -gt 0 ]]; do
    case "$1" in
        --quick) QUICK=1 ;;
        --out) OUTDIR="$2"; shift ;;
        --timeout) TIMEOUT_S="$2"; shift ;;
        -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
        *) echo "gpu.sh: unknown argument '$1' (see bench/gpu.sh --help)" >&2; exit 2 ;;
    esac
    shift
done
OUTDIR="${OUTDIR:-${OUT:+/tmp/lrsm-bench-run}}"   # outside $OUT: only the chosen files come back
OUTDIR="${OUTDIR:-reports/bench-gpu-$(date -u +%Y-%m-%d)}"

if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1; then
    MODE=nvidia
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
    if compgen -G ".gl/*.deb" >/dev/null; then
        for f in .gl/*.deb; do dpkg -x "$f" /; done
        ldconfig
    fi
    for j in /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json /usr/share/glvnd/egl_vendor.d/10_nvidia.json; do
        if [[ -f "$j" ]]; then export __EGL_VENDOR_LIBRARY_FILENAMES="$j"; break; fi
    done
    [[ -f /usr/lib/x86_64-linux-gnu/libEGL.so.1 ]] && export GLCONTEXT_LINUX_LIBEGL=/usr/lib/x86_64-linux-gnu/libEGL.so.1
    [[ -f /usr/lib/x86_64-linux-gnu/libGL.so.1 ]] && export GLCONTEXT_LINUX_LIBGL=/usr/lib/x86_64-linux-gnu/libGL.so.1
    if [[ ! -f .device/site.tar.xz ]]; then
        echo "gpu.sh: .device/site.tar.xz is missing: run 'bash bench/gpu.sh prepare' where pip works, then" \
             "carry .device and .gl" >&2
        exit 2
    fi
    mkdir -p "$SITE" && xz -dc .device/site.tar.xz | tar -C "$SITE" -xf -
    export PYTHONPATH="$SITE:$ROOT${PYTHONPATH:+:$PYTHONPATH}"
    if [[ -f .device/sponza.tar.xz ]]; then
        mkdir -p "$ASSETS" && xz -dc .device/sponza.tar.xz | tar -C "$ASSETS" -xf -
        export LRSM_ASSETS="$ASSETS${LRSM_ASSETS:+:$LRSM_ASSETS}"
    fi
    PY=python3
    VARIANT=cuda_ad_rgb
else
    MODE=local
    if [[ -x .venv/bin/python ]]; then PY=.venv/bin/python; else PY=python3; fi
    export PYTHONPATH="$ROOT${PYTHONPATH:+:$PYTHONPATH}"
    VARIANT=auto
fi
export PYTHONUNBUFFERED=1
export LRSM_CACHE="${LRSM_CACHE:-/tmp/lrsm-cache}"

SCENES=cornell
if "$PY" - <<'EOF'
import sys
from scenes.assets import resolve_asset
from scenes.errors import AssetNotFoundError
from scenes.loader import DATA_DIR
try:
    resolve_asset("crytek-sponza/sponza.obj", scene_file=DATA_DIR / "sponza.toml", key="shapes[0].file")
except AssetNotFoundError:
    sys.exit(1)
EOF
then SCENES=cornell,sponza; else echo "gpu.sh: Sponza asset not found; Cornell only" >&2; fi

if [[ $QUICK == 1 ]]; then
    SPONZA_SIZES="$QUICK_SIZES"
    MITSUBA="$QUICK_MITSUBA"
    ARGS=(--quick --sizes "$QUICK_SIZES" --repeats 2 --min-repeats 1 --no-sweeps --no-triangles "${QUICK_EQ[@]}")
else
    SPONZA_SIZES="$GPU_SPONZA_SIZES"
    MITSUBA="$GPU_MITSUBA"
    ARGS=(--sizes "$GPU_SIZES" --repeats "$GPU_REPEATS" --min-repeats "$GPU_MIN_REPEATS" --case-budget 20
          --no-triangles "${GPU_EQ[@]}")
    if [[ $MODE == local ]]; then
        echo "gpu.sh: warning: no NVIDIA GPU here; the full GPU configuration on llvmpipe takes far longer than" \
             "10 minutes (use --quick)" >&2
    fi
fi
if [[ $SCENES == *sponza* ]]; then
    [[ $QUICK == 1 ]] || ARGS+=(--eq-scene sponza)
else
    MITSUBA="${MITSUBA%%,sponza*}"      # the Sponza Mitsuba case is listed last
fi

echo "gpu.sh: mode=$MODE python=$PY variant=$VARIANT scenes=$SCENES out=$OUTDIR"
"$PY" -c "from renderers.gl.context import GLContext; g = GLContext(); print('gpu.sh: GL_RENDERER', g.renderer_string)"
mkdir -p "$OUTDIR"
if [[ $QUICK == 1 ]]; then
    COST_ARGS=("${QUICK_COST[@]}")
else
    COST_ARGS=(--size "$COST_SIZE" --rounds "$COST_ROUNDS" --spp "$COST_SPP" --scenes ${SCENES//,/ })
fi
t_cost=$SECONDS
set +e
timeout "$COST_TIMEOUT_S" "$PY" bench/lrsm_cost.py "${COST_ARGS[@]}" --mitsuba-variant "$VARIANT" \
    | tee "$OUTDIR/lrsm_cost.md"
echo "gpu.sh: lrsm_cost exit ${PIPESTATUS[0]} in $((SECONDS - t_cost)) s"
# folded vs uniform programs (renderers/gl/variants.py): on llvmpipe folding made LRSM 0.59-0.71x; a GPU
# skips uniform branches, so this says whether the cost ratios above depend on the shader form there
if [[ $QUICK == 1 ]]; then FOLD_ARGS=(--size 64x36 --rounds 1 --scenes cornell); else
    FOLD_ARGS=(--size "$COST_SIZE" --rounds "$COST_ROUNDS" --scenes ${SCENES//,/ }); fi
timeout "$FOLD_TIMEOUT_S" "$PY" bench/constant_folding.py "${FOLD_ARGS[@]}" | tee "$OUTDIR/constant_folding.md"
echo "gpu.sh: constant_folding exit ${PIPESTATUS[0]}"
BENCH_TIMEOUT_S=$((TIMEOUT_S - (SECONDS - t_cost)))
(( BENCH_TIMEOUT_S < 60 )) && BENCH_TIMEOUT_S=60
timeout "$BENCH_TIMEOUT_S" "$PY" -m harness.cli bench --out "$OUTDIR" --scenes "$SCENES" --sponza-sizes "$SPONZA_SIZES" \
    --mitsuba "$MITSUBA" --mitsuba-variant "$VARIANT" "${ARGS[@]}"
rc=$?
set -e
if [[ -n "${OUT:-}" && -d "$OUTDIR" ]]; then
    for f in summary.md bench.csv derived.csv mitsuba.csv equal_quality.csv lrsm_cost.md constant_folding.md; do
        [[ -f "$OUTDIR/$f" ]] && cp "$OUTDIR/$f" "$OUT/$f"
    done
    tar -C "$OUTDIR" -czf "$OUT/bench-run.tar.gz" .
fi
exit $rc
