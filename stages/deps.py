"""The dependencies of every dvc.yaml stage (code, config and upstream data), computed from the code.

``python -m stages.deps`` (or ``--check``) compares each stage's ``deps:`` in dvc.yaml with what
its code uses and prints, per stage, the entries missing and extra; it exits with 1 if any
differ. ``python -m stages.deps --write`` rewrites the ``deps:`` lists of dvc.yaml in place
(every other line, comment and the order of the stages are kept). docs/developing.md, "dvc.yaml
dependencies", says when to run it.

A stage's deps are, in this order:

1. **Python modules**: the stage's module (``cmd: python -m stages.NAME``) and every module of
   ``stages/`` and ``datlan/`` it imports, transitively, found statically with :mod:`ast`:
   imports inside functions count, imports under ``if TYPE_CHECKING:`` do not (they never run),
   importing ``a.b.c`` runs ``a/__init__.py`` and ``a/b/__init__.py`` too. Two lazy imports are
   followed by name: ``from datlan.io import read_table`` loads the submodule that the
   package's ``_LAZY`` table names, and :mod:`datlan.config` imports the modules of its
   ``_LAZY_CLASSES`` whose classes annotate a config group the stage reads. A module of a
   package of ``datlan/`` is listed as its package folder (``datlan/envs``), whether or not
   every module of the package is reached: dvc.lock records one hash per listed file, which
   DVC parses (in pure Python) several times per stage (docs/developing.md, "Where the paper
   profile's time goes"). A folder reruns a stage for an edit of a module it does not import,
   never the other way round.
2. **conf/ files**: ``conf/config.yaml``; ``conf/profile`` (which profile runs is the
   ``profile`` parameter); the file of every group the stage reads (``stage_main(...,
   reads=...)`` in the stage's module, plus :data:`datlan.config.ALWAYS_READ`), with the files
   its own ``defaults`` list pulls in; all of ``conf/env`` for a stage over environments
   (``needs="env"``: one dvc.yaml stage runs every environment of its phase), and all of
   ``conf/scenario`` and ``conf/env`` for a stage over scenarios or one that composes other
   scenarios (``stage.scenario_config``). A
   folder whose files are all read is listed as the folder. Two groups are read but are no
   deps (:data:`NOT_DEPS`).
3. **Upstream data** (``${paths.KEY}`` entries): every ``paths.KEY`` attribute the stage's code
   reads (``stage.cfg.paths.samples``) where ``KEY`` is another stage's output
   (``outs: [${paths.KEY}]``), in the order of the stages that write them. The code read is the
   stage's module, and each function it imports from another module of ``stages/``
   (``from stages._upstream import read_transitions``) with the functions those call in turn:
   only the helpers a stage calls count, not every helper of a shared module.
"""

from __future__ import annotations

import argparse
import ast
import functools
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

__all__ = ["ROOT", "NOT_DEPS", "StageDeps", "module_deps", "stage_deps", "paths_read", "computed", "check", "write",
           "main"]

#: The repository root.
ROOT = Path(__file__).resolve().parents[1]

#: Config groups every stage reads that are not deps, and why.
NOT_DEPS = {
    # dvc.yaml's own `vars` read conf/paths/default.yaml: a changed path changes the stages' outs
    # and deps there, and DVC reruns them.
    "paths": "read by dvc.yaml's vars",
    # conf/workers/default.yaml: the artifacts are byte-identical for any worker count
    # (tests/stages/test_parallel.py).
    "workers": "no artifact depends on it",
}

#: The conf files of the items a stage runs over, by ``stage_main(needs=...)``: a dvc.yaml stage
#: is a multirun over every environment (``env=env1,env2,...``) or every scenario of its phase, so
#: it reads every environment file (and the family bases they pull in), and every scenario file.
ITEM_CONF = {
    "env": ("conf/env",),
    "scenario": ("conf/env", "conf/scenario"),
    "none": (),
}

_CMD = re.compile(r"python -m (stages\.\w+)")


# --------------------------------------------------------------------------------------------
# Python modules
# --------------------------------------------------------------------------------------------

def _modules(root: Path) -> dict[str, Path]:
    """Every module of ``stages/`` and ``datlan/``: dotted name -> file."""
    out = {}
    for top in ("stages", "datlan"):
        for path in sorted((root / top).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            parts = path.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


def _tree(path: Path) -> ast.Module:
    """The syntax tree of ``path``, parsed once per content (modification time and size)."""
    st = path.stat()
    return _parse(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=None)
def _parse(path: str, mtime_ns: int, size: int) -> ast.Module:
    return ast.parse(Path(path).read_text(), path)


def _yaml(path: Path) -> object:
    """``path`` read as YAML, once per content (modification time and size)."""
    st = path.stat()
    return _load_yaml(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=None)
def _load_yaml(path: str, mtime_ns: int, size: int) -> object:
    return yaml.load(Path(path).read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _runtime_nodes(tree: ast.AST) -> Iterable[ast.AST]:
    """The nodes of ``tree``, without the bodies of ``if TYPE_CHECKING:`` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _dict_literal(tree: ast.Module, name: str) -> dict[str, str]:
    """A module-level ``name = {...}`` of string values (``**dict.fromkeys((...), "m")`` too)."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            value = node.value
            if not isinstance(value, ast.Dict):
                return {}
            out = {}
            for key, val in zip(value.keys, value.values):
                if key is None and isinstance(val, ast.Call) and len(val.args) == 2:  # **dict.fromkeys(keys, m)
                    keys, module = ast.literal_eval(val.args[0]), ast.literal_eval(val.args[1])
                    out.update(dict.fromkeys(keys, module))
                elif key is not None:
                    out[ast.literal_eval(key)] = ast.literal_eval(val)
            return out
    return {}


def _parents(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


@functools.lru_cache(maxsize=None)
def _statements(tree: ast.Module) -> tuple[tuple[int, str, tuple[str, ...]], ...]:
    """The import statements that run in ``tree``: ``(level, module, names)``; ``import a.b``
    is ``(-1, "a.b", ())``."""
    out = []
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            out.extend((-1, alias.name, ()) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            out.append((node.level, node.module or "", tuple(alias.name for alias in node.names)))
    return tuple(out)


def _imports(name: str, path: Path, known: Mapping[str, Path], trees: Mapping[str, ast.Module]) -> set[str]:
    """The modules of ``known`` that running module ``name`` imports directly."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for level, module, names in _statements(trees[name]):
        if level < 0:
            found.update(_parents(module))
            continue
        if level:
            base = package.split(".")[: len(package.split(".")) - level + 1]
            target = ".".join(base + ([module] if module else []))
        else:
            target = module
        found.update(_parents(target))
        lazy = _dict_literal(trees[target], "_LAZY") if target in trees else {}
        for alias in names:
            found.add(f"{target}.{alias}")
            if alias in lazy:
                found.add(f"{target}.{lazy[alias]}")
    return {m for m in found if m in known and m != name}


def module_deps(module: str, root: Path = ROOT, extra: Mapping[str, Iterable[str]] = {}) -> set[str]:
    """The modules running ``module`` imports, transitively, itself included (dotted names).

    ``extra``: more direct imports per module (the lazy config classes of :func:`stage_deps`).
    """
    known = _modules(root)
    trees = {name: _tree(path) for name, path in known.items()}
    if module not in known:
        raise ValueError(f"module {module} is not a module of stages/ or datlan/ under {root}")
    seen, todo = set(), [module, *_parents(module)[:-1]]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo.extend(_imports(name, known[name], known, trees))
        todo.extend(p for m in extra.get(name, ()) for p in _parents(m) if p in known)
    return seen


def _lazy_config_modules(groups: Iterable[str], root: Path) -> set[str]:
    """The :data:`datlan.config._LAZY_CLASSES` modules that validating ``groups`` imports: those
    whose class appears in the annotation of a field read (``agents.gsl`` reads one field of
    ``AgentsConfig``, ``agents`` all of them, recursively through the module's own classes)."""
    tree = _tree(root / "datlan/config.py")
    lazy = _dict_literal(tree, "_LAZY_CLASSES")
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}

    def fields(cls: str) -> dict[str, str]:
        node = classes.get(cls)
        return {} if node is None else {
            s.target.id: ast.unparse(s.annotation) for s in node.body
            if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)}

    def names(annotation: str) -> set[str]:
        return set(re.findall(r"[A-Za-z_]\w*", annotation))

    def closure(annotation: str) -> set[str]:
        out, todo = set(), list(names(annotation))
        while todo:
            n = todo.pop()
            if n not in out:
                out.add(n)
                todo.extend(w for a in fields(n).values() for w in names(a))
        return out

    used: set[str] = set()
    top = fields("ExperimentConfig")
    for group in groups:
        head, _, sub = group.partition(".")
        if head not in top:
            continue
        if not sub:
            used |= closure(top[head])
            continue
        used |= names(top[head])  # the holder class itself, then only the field read
        for cls in names(top[head]):
            if sub in fields(cls):
                used |= closure(fields(cls)[sub])
    return {lazy[n] for n in used if n in lazy}


def _package_folder(path: str) -> str:
    """``datlan/envs/grid.py`` -> ``datlan/envs``; top-level modules and ``stages/`` files stay."""
    parts = path.split("/")
    return "/".join(parts[:2]) if parts[0] == "datlan" and len(parts) > 2 else path


def _collapse(files: set[str], candidates: Iterable[str], root: Path, pattern: str) -> list[str]:
    """``files`` (paths relative to ``root``), each folder of ``candidates`` whose ``pattern``
    files are all in ``files`` listed as the folder instead (the outermost such folder)."""
    out = set(files)
    for folder in sorted(candidates, key=lambda f: f.count("/")):
        inside = {p.relative_to(root).as_posix() for p in (root / folder).rglob(pattern)
                  if "__pycache__" not in p.parts}
        if inside and inside <= out:
            out = (out - inside) | {folder}
    return sorted(out)


# --------------------------------------------------------------------------------------------
# conf/ files
# --------------------------------------------------------------------------------------------

def _defaults_closure(file: Path, group: str, root: Path) -> set[str]:
    """``file`` and the files its ``defaults`` list pulls in (``fourroom_base`` in its own group,
    ``paper: datlan_an`` in a subgroup, ``/env@source: env1`` from the top)."""
    conf = root / "conf"
    out = {file.relative_to(root).as_posix()}
    data = _yaml(file) or {}
    for entry in data.get("defaults", []) if isinstance(data, dict) else []:
        if entry == "_self_" or (isinstance(entry, str) and entry.startswith("override ")):
            continue
        if isinstance(entry, str):
            sub, option = group, entry
        else:
            (key, option), = entry.items()
            key = key.removeprefix("override ").split("@")[0]
            if option is None:
                continue
            sub = key.lstrip("/") if key.startswith("/") else f"{group}/{key}"
        path = conf / sub / f"{option}.yaml"
        if path.is_file():
            out |= _defaults_closure(path, sub, root)
    return out


def _group_files(groups: Iterable[str], root: Path) -> set[str]:
    """The conf/ files of the config groups ``groups`` (``dann``, ``agents.gsl``) as
    conf/config.yaml's defaults choose them, with their own defaults."""
    top = _yaml(root / "conf/config.yaml")
    out = set()
    for entry in top["defaults"]:
        if not isinstance(entry, dict):
            continue
        (key, option), = entry.items()
        if key.startswith("override ") or option is None:
            continue
        group, _, package = key.partition("@")
        package = package or group
        if any(package == g or package.startswith(g + ".") for g in groups):
            out |= _defaults_closure(root / "conf" / group / f"{option}.yaml", group, root)
    return out


# --------------------------------------------------------------------------------------------
# Stages
# --------------------------------------------------------------------------------------------

def _stage_main_args(path: Path) -> tuple[str, tuple[str, ...]]:
    """``needs`` and ``reads`` of the ``stage_main(...)`` call of a stage module."""
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "stage_main":
            kw = {k.arg: ast.literal_eval(k.value) for k in node.keywords}
            return kw["needs"], tuple(kw["reads"])
    raise ValueError(f"{path} has no stage_main(..., needs=..., reads=...) call: is it a stage?")


def _calls(path: Path, attr: str) -> bool:
    return any(isinstance(n, ast.Call) and getattr(n.func, "attr", None) == attr
               for n in _runtime_nodes(_tree(path)))


@dataclass(frozen=True)
class StageDeps:
    """What one dvc.yaml stage depends on, besides its upstream data."""

    module: str
    python: tuple[str, ...]
    conf: tuple[str, ...]

    @property
    def entries(self) -> list[str]:
        return [*self.python, *self.conf]


def stage_deps(module: str, root: Path = ROOT) -> StageDeps:
    """The code and conf deps of stage module ``module`` (``stages.explore``)."""
    path = root / Path(*module.split(".")).with_suffix(".py")
    needs, reads = _stage_main_args(path)
    tree = _tree(root / "datlan/config.py")
    always = ast.literal_eval(next(n.value for n in tree.body if isinstance(n, ast.Assign)
                                   and any(getattr(t, "id", None) == "ALWAYS_READ" for t in n.targets)))
    groups = set(reads) | set(always)
    mods = module_deps(module, root, extra={"datlan.config": _lazy_config_modules(groups, root)})
    known = _modules(root)
    files = {known[m].relative_to(root).as_posix() for m in mods}
    python = sorted({_package_folder(p) for p in files})  # stages/ modules stay listed one by one
    stage_file = path.relative_to(root).as_posix()
    python = [stage_file] + [p for p in python if p.startswith("stages/") and p != stage_file] + [
        p for p in python if not p.startswith("stages/")]

    conf = _group_files(groups - set(NOT_DEPS) - {"profile", "env", "scenario"}, root)
    folders = {p.relative_to(root).as_posix() for p in (root / "conf").rglob("*") if p.is_dir()}
    items = set(ITEM_CONF[needs])
    if any(_calls(known[m], "scenario_config") for m in mods if m.startswith("stages.") and m != "stages._common"):
        items |= set(ITEM_CONF["scenario"])
    for folder in items:
        conf |= {p.relative_to(root).as_posix() for p in (root / folder).glob("*.yaml")}
    listed = _collapse(conf, folders, root, "*.yaml")
    return StageDeps(module, tuple(python), ("conf/config.yaml", "conf/profile", *listed))


# --------------------------------------------------------------------------------------------
# Upstream data
# --------------------------------------------------------------------------------------------

def _path_keys(node: ast.AST) -> set[str]:
    """The ``KEY`` of every ``<...>.paths.KEY`` attribute under ``node``."""
    return {n.attr for n in ast.walk(node)
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Attribute) and n.value.attr == "paths"}


def _stage_imports(tree: ast.AST, known: Mapping[str, Path]) -> set[tuple[str, str]]:
    """``(module, name)`` of every ``from stages.X import name`` under ``tree`` (any depth)."""
    return {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 0
            and n.module in known and n.module.startswith("stages.") for a in n.names}


def _function_reads(module: str, name: str, known: Mapping[str, Path], seen: set[tuple[str, str]]) -> set[str]:
    """The ``paths`` keys that function ``name`` of ``module`` reads, with the functions of
    ``stages/`` it calls (by name, in its own module or imported from another)."""
    if (module, name) in seen:
        return set()
    seen.add((module, name))
    tree = _tree(known[module])
    funcs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    if name not in funcs:
        return set()  # a constant or another module's name re-exported: no code to read
    node = funcs[name]
    keys = _path_keys(node)
    imported = {a: m for m, a in _stage_imports(tree, known)}
    called = {n.func.id for n in ast.walk(node) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    for other in called:
        if other in funcs and other != name:
            keys |= _function_reads(module, other, known, seen)
        elif other in imported:
            keys |= _function_reads(imported[other], other, known, seen)
    for m, other in _stage_imports(node, known):
        keys |= _function_reads(m, other, known, seen)
    return keys


def paths_read(module: str, root: Path = ROOT) -> set[str]:
    """Every ``paths`` key that stage module ``module`` reads (module docstring, item 3)."""
    known = _modules(root)
    tree = _tree(known[module])
    keys = set().union(*(_path_keys(n) for n in _runtime_nodes(tree)))
    seen: set[tuple[str, str]] = set()
    for m, name in _stage_imports(tree, known):
        keys |= _function_reads(m, name, known, seen)
    return keys


def _dvc(root: Path) -> dict:
    return _yaml(root / "dvc.yaml")


def _written(stages: Mapping[str, Mapping]) -> dict[str, str]:
    """``paths`` key -> the stage that writes it (``outs: [${paths.KEY}]``), in dvc.yaml's order."""
    out = {}
    for name, stage in stages.items():
        for o in stage.get("do", stage).get("outs", []):
            if isinstance(o, str) and (m := re.fullmatch(r"\$\{paths\.(\w+)\}", o)):
                out[m.group(1)] = name
    return out


def computed(root: Path = ROOT) -> dict[str, list[str]]:
    """Every stage of dvc.yaml: its computed code and conf deps, then its upstream data
    (``${paths.KEY}``, module docstring)."""
    stages = _dvc(root)["stages"]
    written = _written(stages)
    out = {}
    for name, stage in stages.items():
        body = stage.get("do", stage)
        match = _CMD.search(body["cmd"])
        if match is None:
            raise ValueError(f"dvc.yaml stage {name}: cmd {body['cmd']!r} does not run `python -m stages.NAME`")
        reads = paths_read(match.group(1), root)
        upstream = [f"${{paths.{k}}}" for k, writer in written.items() if k in reads and writer != name]
        out[name] = [*stage_deps(match.group(1), root).entries, *upstream]
    return out


def check(root: Path = ROOT) -> list[str]:
    """What differs between dvc.yaml's deps and the computed ones: one line per stage that
    differs (``explore: missing conf/agent/gsl.yaml; extra conf/dann``); empty when up to date."""
    want = computed(root)
    problems = []
    for name, stage in _dvc(root)["stages"].items():
        have = list(stage.get("do", stage).get("deps", []))
        if have == want[name]:
            continue
        missing = [d for d in want[name] if d not in have]
        extra = [d for d in have if d not in want[name]]
        parts = ([f"missing {', '.join(missing)}"] if missing else []) + ([f"extra {', '.join(extra)}"] if extra else [])
        problems.append(f"{name}: {'; '.join(parts) or 'same entries, other order'}")
    return problems


def write(root: Path = ROOT) -> list[str]:
    """Rewrite the ``deps:`` list of every stage of dvc.yaml with the computed one, in place:
    only the list items change. Returns :func:`check`'s lines from before."""
    before = check(root)
    want = computed(root)
    lines = (root / "dvc.yaml").read_text().splitlines(keepends=True)
    out, i, stage, in_stages = [], 0, None, False
    while i < len(lines):
        line = lines[i]
        out.append(line)
        i += 1
        if re.match(r"^stages:\s*$", line):
            in_stages = True
        elif re.match(r"^\S", line) and not line.startswith("#"):
            in_stages = False
        elif in_stages and (m := re.match(r"^  (\w+):\s*$", line)):
            stage = m.group(1)
        deps = re.match(r"^(\s+)deps:\s*$", line)
        if in_stages and deps and stage is not None:
            item = re.match(r"^(\s*)- ", lines[i]) if i < len(lines) else None
            indent = item.group(1) if item else deps.group(1) + "  "
            while i < len(lines) and re.match(rf"^{indent}- ", lines[i]):
                i += 1
            out.extend(f"{indent}- {d}\n" for d in want[stage])
    (root / "dvc.yaml").write_text("".join(out))
    return before


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stages.deps", description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="compare dvc.yaml with the computed deps (default)")
    mode.add_argument("--write", action="store_true", help="rewrite dvc.yaml's deps: lists with the computed deps")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository (default: this one)")
    args = parser.parse_args(argv)
    if args.write:
        changed = write(args.root)
        print("\n".join(f"rewrote {line}" for line in changed) or "dvc.yaml deps: already up to date")
        return 0
    problems = check(args.root)
    if problems:
        print("dvc.yaml deps are out of date (python -m stages.deps --write fixes them):\n" + "\n".join(problems))
        return 1
    print("dvc.yaml deps: up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
