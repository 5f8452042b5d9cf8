"""GLSL loading: ``#include "name.glsl"``, include guards, ``#line`` mapping, readable errors.

Shaders live in ``.glsl`` files next to the Python that uses them.  A file
may ``#include "x.glsl"``; the name is looked up first next to the including
file, then in the registered include directories (the shared
``renderers/gl/glsl`` is registered by default; other renderers call
:func:`register_include_dir` for theirs).  Each file is included at most once
per shader stage (implicit include guard).  ``#line`` directives give every
file its own GLSL source-string number, so a driver error such as Mesa's
``0:12(5): error: ...`` is reported as :class:`ShaderCompileError` naming the
``.glsl`` file and line.

``constants`` (shader permutations): a ``uniform bool|int|uint|float NAME;`` declaration can be
compiled as ``const TYPE NAME = value;`` instead, so the compiler folds the branches a knob selects
(a GPU driver skips a uniform branch at run time; Mesa's llvmpipe runs both sides under a lane
mask, so there a disabled feature still costs its ALU: the LRSM gather was 28 % faster folded,
bit for bit the same image).  Setting a folded name as a uniform is a no-op
(:func:`renderers.gl.lights.set_uniforms` skips names a program lacks).
"""
from __future__ import annotations

import re
from pathlib import Path

from .errors import ShaderCompileError

__all__ = [
    "SHARED_GLSL_DIR",
    "register_include_dir",
    "include_dirs",
    "preprocess",
    "load_program",
    "load_compute",
    "fold_constants",
    "ShaderCompileError",
]

#: The shared GLSL library (brdf.glsl, spot.glsl, light.glsl, material.glsl, ...).
SHARED_GLSL_DIR = Path(__file__).resolve().parent / "glsl"

_INCLUDE_DIRS: list[Path] = [SHARED_GLSL_DIR]

#: ``#line`` numbers encode the file: line = file_index * LINE_STRIDE + line_in_file.  Mesa ignores the
#: source-string number of ``#line`` in its logs (always prints ``0:``), so the file must ride in the line.
LINE_STRIDE = 100000

_INCLUDE_RE = re.compile(r'^\s*#\s*include\s+[<"]([^">]+)[">]\s*$')
_VERSION_RE = re.compile(r"^\s*#\s*version\b")
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C0000: ..."
_MESA_ERR = re.compile(r"(?m)^\s*(\d+):(\d+)\((\d+)\):\s*(error|warning)\s*:?\s*(.*)$")
_NV_ERR = re.compile(r"(?m)^\s*(\d+)\((\d+)\)\s*:\s*(error|warning)\s*\w*\s*:?\s*(.*)$")


def register_include_dir(path) -> None:
    """Add a directory searched by ``#include`` (idempotent; later dirs are searched after earlier ones)."""
    p = Path(path).resolve()
    if p not in _INCLUDE_DIRS:
        _INCLUDE_DIRS.append(p)


def include_dirs() -> list[Path]:
    """The registered include directories, in search order."""
    return list(_INCLUDE_DIRS)


def _resolve(name: str, including: Path | None, extra: tuple[Path, ...]) -> Path:
    cands = ([including.parent] if including is not None else []) + list(extra) + _INCLUDE_DIRS
    for d in cands:
        p = (d / name).resolve()
        if p.is_file():
            return p
    where = str(including) if including is not None else "<program>"
    raise ShaderCompileError(where, None, f'#include "{name}" not found; searched: '
                             + ", ".join(str(d) for d in cands))


_UNIFORM_DECL = r"(?m)^(\s*)uniform\s+(bool|int|uint|float)\s+{name}\s*;"


def _const_literal(name: str, gl_type: str, value) -> str:
    if gl_type == "bool":
        if not isinstance(value, (bool, int)) or (not isinstance(value, bool) and value not in (0, 1)):
            raise ValueError(f"constant {name} (bool) got {value!r}: pass True/False")
        return "true" if value else "false"
    if gl_type in ("int", "uint"):
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(f"constant {name} ({gl_type}) got the non-integer {value!r}")
        v = int(value)
        if gl_type == "uint" and v < 0:
            raise ValueError(f"constant {name} (uint) got the negative {v}")
        return f"{v}u" if gl_type == "uint" else str(v)
    v = float(value)
    if v != v or v in (float("inf"), float("-inf")):
        raise ValueError(f"constant {name} (float) got {v!r}: GLSL has no literal for it")
    return repr(v) if ("." in repr(v) or "e" in repr(v)) else repr(v) + ".0"


def fold_constants(source: str, constants: dict, *, where: str = "<program>", required: bool = True,
                   folded: set | None = None) -> str:
    """Rewrite ``uniform TYPE NAME;`` as ``const TYPE NAME = value;`` for every ``NAME -> value``.

    Parameters
    ----------
    source : str
        Preprocessed GLSL (includes resolved).
    constants : dict
        Uniform name -> Python bool / int / float; the declared GLSL type decides the literal.
    where : str, keyword-only
        The stage file, named in errors.
    required : bool, keyword-only
        Every name must be declared in ``source`` (False: names it lacks are left alone; a program's
        other stages may declare them).
    folded : set, keyword-only
        Receives the names folded here.

    Raises
    ------
    ShaderCompileError
        A name that has no scalar ``uniform`` declaration in ``source`` (renamed or mistyped: folding
        it silently would leave the uniform unset), or a value its type cannot hold.
    """
    for name, value in constants.items():
        pat = re.compile(_UNIFORM_DECL.format(name=re.escape(name)))
        m = pat.search(source)
        if m is None and not required:
            continue
        if m is None:
            raise ShaderCompileError(where, None, f"cannot fold {name!r}: no 'uniform bool|int|uint|float "
                                                  f"{name};' declaration in the stage (check the name)")
        # every declaration (one per branch of an #if/#else is legal GLSL), each with its own type's literal
        try:
            source = pat.sub(lambda mm: f"{mm.group(1)}const {mm.group(2)} {name} = "
                                        f"{_const_literal(name, mm.group(2), value)};", source)
        except ValueError as exc:
            raise ShaderCompileError(where, None, str(exc)) from None
        if folded is not None:
            folded.add(name)
    return source


def preprocess(path, *, defines: dict | None = None, search_dirs=()) -> tuple[str, list[str]]:
    """Resolve includes of the stage file ``path``.

    Parameters
    ----------
    path : str or Path
        The stage's top ``.glsl`` file; its first non-comment line must be ``#version``.
    defines : dict, keyword-only
        ``NAME -> value`` emitted as ``#define NAME value`` right after ``#version``.
    search_dirs : iterable of Path, keyword-only
        Extra include directories searched before the registered ones.

    Returns
    -------
    source : str
        GLSL text with ``#line N S`` directives.
    files : list of str
        ``files[S]`` is the file of source-string number ``S``.
    """
    top = Path(path).resolve()
    if not top.is_file():
        raise ShaderCompileError(str(top), None, "shader file not found")
    extra = tuple(Path(d).resolve() for d in search_dirs)
    files: list[str] = []
    seen: set[Path] = set()
    out: list[str] = []

    def emit(p: Path, is_top: bool):
        seen.add(p)
        idx = len(files)
        files.append(str(p))
        lines = p.read_text().splitlines()
        start = 0
        if is_top:
            for i, ln in enumerate(lines):
                if _VERSION_RE.match(ln):
                    out.append(ln)
                    for k, v in (defines or {}).items():
                        out.append(f"#define {k} {_glsl_value(v)}")
                    start = i + 1
                    break
                if ln.strip() and not ln.strip().startswith("//"):
                    raise ShaderCompileError(str(p), i + 1, "the first line of a stage file must be #version")
            else:
                raise ShaderCompileError(str(p), 1, "missing #version line")
        out.append(f"#line {idx * LINE_STRIDE + start + 1} {idx}")
        for i in range(start, len(lines)):
            m = _INCLUDE_RE.match(lines[i])
            if m:
                inc = _resolve(m.group(1), p, extra)
                if inc not in seen:
                    emit(inc, False)
                out.append(f"#line {idx * LINE_STRIDE + i + 2} {idx}")
            elif _VERSION_RE.match(lines[i]) and not is_top:
                raise ShaderCompileError(str(p), i + 1, "an included file must not have a #version line")
            else:
                out.append(lines[i])

    emit(top, True)
    return "\n".join(out) + "\n", files


def _glsl_value(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _translate(log: str, files: list[str]) -> tuple[str, int | None, str, str]:
    """Map source numbers in a driver log to file names; return (file, line, first message, log)."""
    first = None

    def sub_mesa(m):
        nonlocal first
        line, col, kind, msg = int(m.group(2)), m.group(3), m.group(4), m.group(5)
        s, line = divmod(line, LINE_STRIDE)
        f = files[s] if s < len(files) else f"<source {s}>"
        if first is None and kind == "error":
            first = (f, line, msg.strip())
        return f"{f}:{line}({col}): {kind}: {msg}"

    def sub_nv(m):
        nonlocal first
        line, kind, msg = int(m.group(2)), m.group(3), m.group(4)
        s, line = divmod(line, LINE_STRIDE)
        f = files[s] if s < len(files) else f"<source {s}>"
        if first is None and kind == "error":
            first = (f, line, msg.strip())
        return f"{f}:{line}: {kind}: {msg}"

    text = _MESA_ERR.sub(sub_mesa, log)
    if first is None:
        text = _NV_ERR.sub(sub_nv, text)
    if first is None:
        return (files[0] if files else "<program>"), None, log.strip().splitlines()[-1] if log.strip() else "error", text
    return first[0], first[1], first[2], text


def _build(ctx, stages: dict[str, Path], defines, search_dirs, compute: bool, constants=None):
    import moderngl

    sources, tables = {}, {}
    folded: set = set()
    for stage, p in stages.items():
        if p is None:
            continue
        src, files = preprocess(p, defines=defines, search_dirs=search_dirs)
        if constants:  # every stage that declares a name folds it (a uniform shared by two stages stays one value)
            src = fold_constants(src, constants, where=str(p), required=False, folded=folded)
        sources[stage], tables[stage] = src, files
    missing = sorted(set(constants or ()) - folded)
    if missing:
        where = ", ".join(str(p) for p in stages.values() if p is not None)
        raise ShaderCompileError(where, None, f"cannot fold {', '.join(map(repr, missing))}: no stage declares "
                                              "'uniform bool|int|uint|float NAME;' (check the name)")
    try:
        if compute:
            return ctx.compute_shader(sources["compute_shader"])
        return ctx.program(**sources)
    except moderngl.Error as exc:
        log = str(exc)
        low = log.lower()
        # moderngl prints the failing stage's name on its own line ("fragment_shader\n=====")
        m = re.search(r"(?m)^(vertex_shader|fragment_shader|geometry_shader|compute_shader)\s*$", log)
        stage = m.group(1) if m and m.group(1) in sources else next(iter(sources))
        f, line, msg, text = _translate(log, tables[stage])
        if line is None and "link" in low:
            f = ", ".join(str(stages[s]) for s in sources)
            msg = "program failed to link"
        raise ShaderCompileError(f, line, msg, text) from None


def load_program(ctx, *, vertex, fragment=None, geometry=None, defines: dict | None = None, search_dirs=(),
                 constants: dict | None = None):
    """Compile and link a program from ``.glsl`` files.

    Parameters
    ----------
    ctx : moderngl.Context
    vertex, fragment, geometry : str or Path, keyword-only
        Stage files (``fragment``/``geometry`` optional).
    defines : dict, keyword-only
        Preprocessor definitions injected after ``#version``.
    search_dirs : iterable of Path, keyword-only
        Extra include directories for this program.
    constants : dict, keyword-only
        Uniforms compiled as constants in every stage that declares them (:func:`fold_constants`).

    Returns
    -------
    moderngl.Program
        Owned by the caller (track it with :class:`~renderers.gl.objects.GLObjects`).

    Raises
    ------
    ShaderCompileError
        With the ``.glsl`` file and line of the first error.
    """
    stages = {"vertex_shader": Path(vertex),
              "fragment_shader": Path(fragment) if fragment else None,
              "geometry_shader": Path(geometry) if geometry else None}
    return _build(ctx, stages, defines, search_dirs, compute=False, constants=constants)


def load_compute(ctx, path, *, defines: dict | None = None, search_dirs=(), constants: dict | None = None):
    """Compile a compute shader from a ``.glsl`` file (see :func:`load_program`)."""
    return _build(ctx, {"compute_shader": Path(path)}, defines, search_dirs, compute=True, constants=constants)
