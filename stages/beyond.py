"""The beyond-the-paper pipeline, beyond/dvc.yaml, generated from conf/beyond/ablations.yaml.

    python -m stages.beyond            # (or --check) is beyond/dvc.yaml what the conf makes? exit 1 if not
    python -m stages.beyond --write    # rewrite beyond/dvc.yaml
    python -m stages.beyond --list     # the variants, the multi-source scenarios and their stages

beyond/dvc.yaml is a second DVC pipeline (issue 14; docs/ablations.md): plain ``dvc repro`` runs
./dvc.yaml only, ``dvc repro beyond/dvc.yaml`` (``make ablations``) runs it and the main stages
it needs. It has no stage of its own code but the last: every other one runs a MAIN stage
(``python -m stages.NAME``, the command of dvc.yaml) with Hydra overrides.

- A variant of ``variants`` reruns its ``first_phase`` and every main stage after it that leads
  to learn_target (train_dann -> filter_knn -> learn_target), over dvc.yaml's
  ``items.scenarios``, with its overrides, ``++scenario.agents=[...]`` (conf's ``agents``) and
  ``paths.<phase>=<root>/<variant>/<phase>`` for each phase it reruns; the phases before its
  first are the main ones (``${paths.<phase>}``).
- ``multi_source``: the scenarios of conf/scenario/ with ``pipeline: beyond`` run the main
  stages from its ``first_phase`` to its ``last_phase`` under ``<root>/<name>/<phase>``; a
  stage over environments (learn_source) runs every source those scenarios name.
- ``beyond_report`` (stages/beyond_report.py) reads them all and writes conf/beyond/report.yaml's
  ``paths.output`` (reports/beyond: README.md, tables, figures, metrics.json as DVC metrics).

Each stage has ``wdir: ..`` (paths read as in dvc.yaml), the ``params:`` of its main stage (from
../params.yaml, so ``dvc exp run -S`` edits apply), the code and conf deps of
:func:`stages.deps.stage_deps`, and its upstream data as the main stage's, each rerun phase
replaced by the chain's folder. conf/beyond/ablations.yaml itself is no dep of the rerun stages:
their commands carry everything it says (a new title reruns nothing, a new override reruns its
variant's stages only).
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from stages.deps import ROOT, _yaml, stage_deps

__all__ = ["ABLATIONS", "BEYOND_DVC", "REPORT_STAGE", "Variant", "Chain", "load_plan", "chains", "pipeline",
           "render", "check", "write", "main"]

#: The one source of truth, and the file generated from it (both relative to the repository).
ABLATIONS = Path("conf/beyond/ablations.yaml")
BEYOND_DVC = Path("beyond/dvc.yaml")
#: The beyond report's own config (ABLREPORT's stage): where it writes.
REPORT_CONF = Path("conf/beyond/report.yaml")
#: The last stage (a module of stages/).
REPORT_STAGE = "beyond_report"
#: Separates a chain's name from the main stage's in a beyond stage's name (`knn_off--filter_knn`).
SEP = "--"

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_PATHS = re.compile(r"^\$\{paths\.(\w+)\}$")
_ITEMS = re.compile(r"\$\{items\.(\w+)\}")
_MODULE = re.compile(r"python -m (stages\.\w+)")


class PlanError(ValueError):
    """conf/beyond/ablations.yaml (or what it names) is wrong; the message names the value."""


@dataclass(frozen=True)
class Variant:
    """One ablation: ``name``, a one-line ``title``, Hydra ``overrides``, the first main stage
    whose output they change (``None``: an agent of the main grid, no rerun)."""

    name: str
    title: str
    overrides: tuple[str, ...]
    first_phase: str | None


@dataclass(frozen=True)
class Chain:
    """Main stages rerun into ``<root>/<name>/<phase>``: over ``scenarios``, with ``overrides``."""

    name: str
    title: str
    first: str
    last: str
    scenarios: tuple[str, ...]
    overrides: tuple[str, ...]
    #: Only for its stages over scenarios (a ``scenario`` node in a stage over environments
    #: would be a scenario without a name): ``++scenario.agents=[...]``.
    scenario_overrides: tuple[str, ...] = ()


# --------------------------------------------------------------------------------------------
# Reading the plan and the main pipeline
# --------------------------------------------------------------------------------------------

def _load(path: Path) -> object:
    """``path`` read as YAML (libyaml's parser, once per content: stages.deps' reader); not to be
    mutated."""
    try:
        return _yaml(path)
    except OSError as err:
        raise PlanError(f"{path}: cannot be read ({err.strerror})") from None


def main_pipeline(root: Path = ROOT) -> dict:
    """dvc.yaml as written (``${...}`` unresolved)."""
    return _load(root / "dvc.yaml")


def main_items(root: Path = ROOT) -> dict[str, list[str]]:
    """dvc.yaml's ``vars`` ``items``: the main grid's scenarios, sources, targets, envs."""
    for entry in main_pipeline(root).get("vars", []):
        if isinstance(entry, dict) and "items" in entry:
            return {k: str(v).split(",") for k, v in entry["items"].items()}
    raise PlanError(f"{root / 'dvc.yaml'}: no `items` under vars")


def load_plan(root: Path = ROOT) -> dict:
    """conf/beyond/ablations.yaml, checked: ``root``, ``agents``, ``variants`` (a list of
    :class:`Variant`) and ``multi_source``. A wrong entry fails naming the file, the key and the
    value."""
    path = root / ABLATIONS
    data = _load(path)
    where = str(ABLATIONS)
    if not isinstance(data, dict):
        raise PlanError(f"{where}: expected a mapping with root, agents, variants, multi_source")
    allowed = {"root", "agents", "variants", "multi_source"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise PlanError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    stages = main_pipeline(root)["stages"]
    base = str(data.get("root", ""))
    if not base or base.startswith(("/", "..")) or base.rstrip("/") in {str(v) for v in _main_paths(root).values()}:
        raise PlanError(f"{where}: root {base!r} must be a folder inside the repository of its own (data/beyond)")
    agents = data.get("agents")
    if not isinstance(agents, list) or not agents or not all(isinstance(a, str) for a in agents):
        raise PlanError(f"{where}: agents must be a list of the agents a variant's learn_target runs, got {agents!r}")
    variants, seen = [], set()
    for i, entry in enumerate(data.get("variants") or []):
        at = f"{where}: variants[{i}]"
        if not isinstance(entry, dict) or set(entry) != {"name", "title", "overrides", "first_phase"}:
            raise PlanError(f"{at}: expected the keys name, title, overrides, first_phase, got {entry!r}")
        name, first = entry["name"], entry["first_phase"]
        if not isinstance(name, str) or not _NAME.fullmatch(name) or SEP in name:
            raise PlanError(f"{at}: name {name!r} must be letters, digits and '_' (a folder and a DVC stage name)")
        if name in seen:
            raise PlanError(f"{at}: name {name!r} is used twice; give each variant its own")
        seen.add(name)
        overrides = entry["overrides"]
        if not isinstance(overrides, list) or not all(isinstance(o, str) and "=" in o for o in overrides):
            raise PlanError(f"{at} ({name}): overrides must be a list of Hydra overrides key=value, got {overrides!r}")
        if first is not None and first not in stages:
            raise PlanError(f"{at} ({name}): first_phase {first!r} is not a stage of dvc.yaml; "
                            f"choose one of {list(stages)} (or null: an agent of the main grid)")
        if (first is None) != (not overrides):
            raise PlanError(f"{at} ({name}): a variant with overrides needs a first_phase, one without none "
                            f"(first_phase: null is an agent of the main grid), got {first!r} and {overrides!r}")
        variants.append(Variant(name, str(entry["title"]), tuple(overrides), first))
    multi = data.get("multi_source") or {}
    if set(multi) != {"name", "first_phase", "last_phase"}:
        raise PlanError(f"{where}: multi_source needs the keys name, first_phase, last_phase, got {multi!r}")
    for key in ("first_phase", "last_phase"):
        if multi[key] not in stages:
            raise PlanError(f"{where}: multi_source.{key} {multi[key]!r} is not a stage of dvc.yaml ({list(stages)})")
    if multi["name"] in seen or not _NAME.fullmatch(str(multi["name"])):
        raise PlanError(f"{where}: multi_source.name {multi['name']!r} must be a name of its own (letters, digits, '_')")
    return {"root": base.rstrip("/"), "agents": tuple(agents), "variants": tuple(variants), "multi_source": multi}


def _main_paths(root: Path) -> dict[str, str]:
    data = _load(root / "conf/paths/default.yaml")
    return {k: v for k, v in data["paths"].items() if isinstance(v, str)}


def scenario_file(root: Path, name: str) -> dict:
    path = root / "conf/scenario" / f"{name}.yaml"
    if not path.is_file():
        raise PlanError(f"scenario {name!r}: {path.relative_to(root)} does not exist")
    return _load(path) or {}


def scenario_sources(root: Path, name: str) -> list[str]:
    """The source environments of a scenario file, from its defaults (``/env@source: env1``,
    ``/env@extra_sources.env2: env2``), the first source first."""
    first, extra = [], []
    for entry in scenario_file(root, name).get("defaults", []):
        if isinstance(entry, dict):
            (key, value), = entry.items()
            if key == "/env@source":
                first.append(value)
            elif key.startswith("/env@extra_sources."):
                extra.append(value)
    return first + extra


def beyond_scenarios(root: Path = ROOT) -> tuple[str, ...]:
    """The scenarios of conf/scenario/ marked ``pipeline: beyond``, by name."""
    out = [p.stem for p in sorted((root / "conf/scenario").glob("*.yaml"))
           if (_load(p) or {}).get("pipeline") == "beyond"]
    main = set(main_items(root)["scenarios"])
    clash = [s for s in out if s in main]
    if clash:
        raise PlanError(f"scenarios {clash} have `pipeline: beyond` but are in dvc.yaml's items.scenarios; "
                        "a scenario belongs to one pipeline")
    return tuple(out)


def chains(root: Path = ROOT) -> tuple[Chain, ...]:
    """The rerun chains: one per variant with a first phase, then the multi-source chain."""
    plan = load_plan(root)
    items = tuple(main_items(root)["scenarios"])
    # `++` (add or override): a multirun composes its config once before choosing the scenario
    # group, and a plain `scenario.agents=` override of the absent node fails there.
    agents = "++scenario.agents=[" + ",".join(plan["agents"]) + "]"
    out = [Chain(v.name, v.title, v.first_phase, "learn_target", items, v.overrides, (agents,))
           for v in plan["variants"] if v.first_phase is not None]
    multi = plan["multi_source"]
    scenarios = beyond_scenarios(root)
    if scenarios:
        out.append(Chain(multi["name"], "multi-source transfer and its single-source comparisons",
                         multi["first_phase"], multi["last_phase"], scenarios, ()))
    return tuple(out)


# --------------------------------------------------------------------------------------------
# The generated pipeline
# --------------------------------------------------------------------------------------------

def _upstream(stage: Mapping) -> list[str]:
    """The ``paths`` keys of a main stage's upstream data deps, in its order."""
    return [m.group(1) for d in stage.get("deps", []) if isinstance(d, str) and (m := _PATHS.match(d))]


def _out(name: str, stage: Mapping) -> str:
    outs = [o for o in stage.get("outs", []) if isinstance(o, str) and _PATHS.match(o)]
    if len(outs) != 1:
        raise PlanError(f"dvc.yaml stage {name}: expected one output ${{paths.<phase>}}, got {stage.get('outs')}")
    return _PATHS.match(outs[0]).group(1)


def chain_stages(first: str, last: str, stages: Mapping[str, Mapping]) -> list[str]:
    """The main stages a chain reruns, in dvc.yaml's order: ``first``, then every stage that
    reads the output of one already in, as long as it is ``last`` or leads to it."""
    names = list(stages)
    outs = {n: _out(n, stages[n]) for n in names[: names.index(last) + 1]}
    producer = {v: k for k, v in outs.items()}
    leads = {last}
    for n in reversed(names[: names.index(last)]):
        if any(producer.get(k) == n for m in leads for k in _upstream(stages[m])):
            leads.add(n)
    if first not in leads:
        raise PlanError(f"stage {first} does not lead to {last} in dvc.yaml; a chain reruns from a stage before it")
    run = [first]
    for n in names[names.index(first) + 1:]:
        if n in leads and any(producer.get(k) in run for k in _upstream(stages[n])):
            run.append(n)
    return run


def _envs_order(root: Path) -> list[str]:
    return main_items(root)["envs"]


def _items(root: Path, stage: str, cmd: str, chain: Chain) -> str:
    """The main command with its ``${items.X}`` replaced by the chain's items."""
    def repl(match: re.Match) -> str:
        key = match.group(1)
        if key == "scenarios":
            return ",".join(chain.scenarios)
        if key == "sources":
            names = {s for sc in chain.scenarios for s in scenario_sources(root, sc)}
            order = _envs_order(root)
            return ",".join(sorted(names, key=lambda e: (order.index(e) if e in order else len(order), e)))
        raise PlanError(f"chain {chain.name}: stage {stage} runs over items.{key}; a chain reruns stages over "
                        "scenarios or their sources only")
    return _ITEMS.sub(repl, cmd)


def _stage(root: Path, name: str, main: Mapping, chain: Chain, rerun: Mapping[str, str], base: str,
           code: dict[str, list[str]]) -> dict:
    module = _MODULE.search(main["cmd"]).group(1)
    if module not in code:  # one computation per module and call of pipeline()
        code[module] = stage_deps(module, root).entries
    mine = _out(name, main)
    keys = [mine, *(k for k in _upstream(main) if k in rerun)]
    paths = [f"paths.{k}={base}/{chain.name}/{k}" for k in sorted(set(keys), key=keys.index)]
    # Hydra names a job's log folder by its overrides (conf/config.yaml, hydra.sweep.subdir): the
    # paths.* ones are left out of the name, which would pass the file system's 255 bytes.
    short = f"hydra.job.config.override_dirname.exclude_keys=[{','.join(p.partition('=')[0] for p in paths)}]"
    overrides = [*chain.overrides, *(chain.scenario_overrides if "${items.scenarios}" in main["cmd"] else ())]
    cmd = " ".join([_items(root, name, main["cmd"], chain), *map(shlex.quote, [*overrides, *paths, short])])
    deps = [*code[module],
            *(f"{base}/{chain.name}/{k}" if k in rerun else f"${{paths.{k}}}" for k in _upstream(main))]
    return {"comment": f"{chain.name}: {chain.title}; {name}", "cmd": cmd, "params": list(main.get("params", [])),
            "deps": deps, "outs": [f"{base}/{chain.name}/{mine}"], "metrics": []}


def _report_stage(root: Path, plan: dict, all_chains: Sequence[Chain]) -> dict:
    module = f"stages.{REPORT_STAGE}"
    if not (root / "stages" / f"{REPORT_STAGE}.py").is_file():
        raise PlanError(f"stages/{REPORT_STAGE}.py does not exist: the beyond pipeline ends with that stage")
    code = stage_deps(module, root).entries
    if "conf/beyond" not in code:
        code.append("conf/beyond")  # ablations.yaml and report.yaml: read by this stage alone
    from stages.deps import _stage_main_args

    _, reads = _stage_main_args(root / "stages" / f"{REPORT_STAGE}.py")
    mirrored = set(_load(root / "params.yaml") or {})
    params = ["profile", *(g for g in reads if g.split(".")[0] in mirrored)]
    data = ["${paths.target}", "${paths.metrics}"]
    for chain in all_chains:
        folder = f"{plan['root']}/{chain.name}"
        data.extend([f"{folder}/target", f"{folder}/metrics"] if chain.last == "compute_metrics"
                    else [f"{folder}/target"])
    output = str((_load(root / REPORT_CONF) or {}).get("paths", {}).get("output", "")).rstrip("/")
    if not output:
        raise PlanError(f"{REPORT_CONF}: paths.output (the beyond report's folder) is not set")
    return {"comment": "the ablation and multi-source report (stages/beyond_report.py); reports/ keeps this "
                       "folder when the main report replaces it (stages/_common.py, FOREIGN_ENTRIES)",
            "cmd": f"python -m stages.{REPORT_STAGE} profile=${{profile}}", "params": params,
            "deps": [*code, *data], "outs": [f"{output}/README.md", f"{output}/tables", f"{output}/figures"],
            "metrics": [f"{output}/metrics.json"], "cache": False}


def pipeline(root: Path = ROOT) -> dict[str, dict]:
    """Every stage of beyond/dvc.yaml: name -> comment, cmd, params, deps, outs, metrics."""
    plan = load_plan(root)
    stages = main_pipeline(root)["stages"]
    out: dict[str, dict] = {}
    all_chains = chains(root)
    code: dict[str, list[str]] = {}
    for chain in all_chains:
        run = chain_stages(chain.first, chain.last, stages)
        rerun = {_out(n, stages[n]): n for n in run}
        for name in run:
            out[f"{chain.name}{SEP}{name}"] = _stage(root, name, stages[name], chain, rerun, plan["root"], code)
    out[REPORT_STAGE] = _report_stage(root, plan, all_chains)
    return out


_HEADER = """\
# GENERATED by `python -m stages.beyond --write` from conf/beyond/ablations.yaml: edit that file and
# regenerate (`python -m stages.beyond --check` fails on a stale copy). Do not edit by hand.
#
# Beyond the paper (issue 14; docs/ablations.md): the ablations of DATL_AN-MF and multi-source
# transfer, a DVC pipeline of its own. Plain `dvc repro` (make repro) runs ./dvc.yaml only;
# `dvc repro beyond/dvc.yaml` (make ablations) runs this one, and first the main stages it needs.
# Each stage but the last runs a MAIN stage with overrides, in the repository root (wdir: ..),
# writing under data/beyond/<variant>/<phase>; the main data/ folders are read, never written.
vars:
  - ../conf/paths/default.yaml
  - ../params.yaml
"""


def _scalar(text: str) -> str:
    """``text`` as a YAML scalar: plain when it reads back as itself, else double-quoted."""
    plain = not re.search(r":\s|\s#|^[\[\]{}&*!|>'\"%@`,?-]", text)
    if plain:
        try:
            plain = yaml.load(text, Loader=_LOADER) == text
        except yaml.YAMLError:
            plain = False
    return text if plain else json.dumps(text)


def render(root: Path = ROOT) -> str:
    """The text of beyond/dvc.yaml."""
    lines = [_HEADER, "stages:\n"]
    stages = pipeline(root)
    for name, st in stages.items():
        lines.append(f"  # {st['comment']}\n  {name}:\n    wdir: ..\n    cmd: {_scalar(st['cmd'])}\n")
        for key in ("params", "deps"):
            lines.append(f"    {key}:\n" + "".join(f"      - {_scalar(v)}\n" for v in st[key]))
        cache = st.get("cache", True)
        for key in ("outs", "metrics"):
            if not st[key]:
                continue
            lines.append(f"    {key}:\n")
            for v in st[key]:
                lines.append(f"      - {_scalar(v)}:\n          cache: false\n" if not cache or key == "metrics"
                             else f"      - {_scalar(v)}\n")
        lines.append("\n")
    text = "".join(lines).rstrip("\n") + "\n"
    _same_structure(text, stages)
    return text


def _same_structure(text: str, stages: Mapping[str, Mapping]) -> None:
    """The rendered text parses back to ``stages`` (a guard on :func:`render`'s own YAML)."""
    parsed = yaml.load(text, Loader=_LOADER)["stages"]
    for name, st in stages.items():
        got = parsed[name]
        outs = [next(iter(o)) if isinstance(o, dict) else o for o in got.get("outs", [])]
        metrics = [next(iter(o)) for o in got.get("metrics", [])]
        if (got["cmd"], got["params"], got["deps"], outs, metrics) != (st["cmd"], st["params"], st["deps"],
                                                                       st["outs"], st["metrics"]):
            raise AssertionError(f"render: stage {name} does not read back as generated")


def check(root: Path = ROOT) -> list[str]:
    """What differs between beyond/dvc.yaml and what conf/ makes: one line per stage missing,
    extra or changed (and which of its keys); empty when up to date."""
    path = root / BEYOND_DVC
    want = render(root)
    if not path.is_file():
        return [f"{BEYOND_DVC} does not exist"]
    have_text = path.read_text(encoding="utf-8")
    if have_text == want:
        return []
    try:
        have = (yaml.load(have_text, Loader=_LOADER) or {}).get("stages", {}) or {}
    except yaml.YAMLError as err:
        return [f"{BEYOND_DVC} is not valid YAML ({err})"]
    wanted = yaml.load(want, Loader=_LOADER)["stages"]
    problems = [f"stage {n}: missing" for n in wanted if n not in have]
    problems += [f"stage {n}: not in conf/beyond/ablations.yaml (extra)" for n in have if n not in wanted]
    for n in wanted:
        if n in have and have[n] != wanted[n]:
            keys = sorted({*have[n], *wanted[n]} - {k for k in {*have[n], *wanted[n]}
                                                    if have[n].get(k) == wanted[n].get(k)})
            problems.append(f"stage {n}: {', '.join(keys)} differ")
    return problems or ["comments or layout differ"]


def write(root: Path = ROOT) -> list[str]:
    """Write beyond/dvc.yaml; returns :func:`check`'s lines from before."""
    before = check(root)
    (root / BEYOND_DVC).parent.mkdir(exist_ok=True)
    (root / BEYOND_DVC).write_text(render(root), encoding="utf-8")
    return before


def describe(root: Path = ROOT) -> list[str]:
    """The variants, the multi-source scenarios and the stages each reruns (``--list``)."""
    plan = load_plan(root)
    stages = main_pipeline(root)["stages"]
    lines = []
    for v in plan["variants"]:
        run = chain_stages(v.first_phase, "learn_target", stages) if v.first_phase else []
        lines.append(f"{v.name}: {v.title}; " + (f"{' '.join(v.overrides)}; reruns {', '.join(run)}" if run
                                                  else "an agent of the main grid, no rerun"))
    for chain in chains(root):
        if chain.name == plan["multi_source"]["name"]:
            lines.append(f"{chain.name}: {', '.join(chain.scenarios)}; reruns "
                         f"{', '.join(chain_stages(chain.first, chain.last, stages))}")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stages.beyond", description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="compare beyond/dvc.yaml with conf/ (default)")
    mode.add_argument("--write", action="store_true", help="rewrite beyond/dvc.yaml from conf/beyond/ablations.yaml")
    mode.add_argument("--list", action="store_true", help="the variants and scenarios, and what each reruns")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository (default: this one)")
    args = parser.parse_args(argv)
    try:
        if args.list:
            print("\n".join(describe(args.root)))
            return 0
        if args.write:
            changed = write(args.root)
            print("\n".join(f"rewrote {line}" for line in changed) or f"{BEYOND_DVC}: already up to date")
            return 0
        problems = check(args.root)
    except PlanError as err:
        print(f"Error: {err}", file=sys.stderr)
        return 2
    if problems:
        print(f"{BEYOND_DVC} is out of date (python -m stages.beyond --write regenerates it from {ABLATIONS}):\n"
              + "\n".join(problems))
        return 1
    print(f"{BEYOND_DVC}: up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
