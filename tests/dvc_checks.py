"""Checks of dvc.yaml against the code (used by tests/test_dvc_deps.py): every stage's deps cover the import
closure of its script, and its declared params are exactly the params its code reads.

Which params a stage reads is recorded, not guessed: every stage module has ``parser()`` and
``configure(params, args)`` (the part of the stage that reads params.yaml, before any data), and ``configure`` is
called with a mapping that records each value and each key set it hands out. Nothing is trained.
"""
from __future__ import annotations

import importlib.util
import re
import shlex
import sys
from collections.abc import Mapping
from pathlib import Path

import yaml

from nerfpipe.core.provenance import import_closure, runs_code


class RecordingMapping(Mapping):
    """A read-only view of a params mapping that records the dotted paths of what is read: scalar and list values
    (``a.b.c``) and key sets (iterating ``a.b`` records ``a.b``)."""

    def __init__(self, data: Mapping, path: str = "", reads: set | None = None):
        self._data, self._path = data, path
        self.reads: set[str] = set() if reads is None else reads

    def _child(self, key) -> str:
        return f"{self._path}.{key}" if self._path else str(key)

    def __getitem__(self, key):
        value = self._data[key]
        path = self._child(key)
        if isinstance(value, Mapping):
            return RecordingMapping(value, path, self.reads)
        self.reads.add(path)
        return value

    def __iter__(self):
        if self._path:
            self.reads.add(self._path)
        return iter(self._data)

    def __len__(self):
        return len(self._data)


def _stages_of(r, repo: Path, dvcfile: str) -> list:
    """The stages of one dvc.yaml of the repo (the index holds every profile's too)."""
    target = (Path(repo) / dvcfile).resolve()
    return [stage for stage in r.index.stages if Path(stage.path).resolve() == target]


def stage_records(repo: Path, dvcfile: str = "dvc.yaml") -> list[dict]:
    """Every stage of ``repo``'s dvc.yaml (foreach / matrix expanded): name, cmd, file deps and params."""
    from dvc.repo import Repo
    out = []
    with Repo(str(repo)) as r:
        for stage in _stages_of(r, repo, dvcfile):
            deps, params = [], []
            for dep in stage.deps:
                if hasattr(dep, "params") and dep.def_path.endswith("params.yaml"):
                    params.extend(dep.params or [])
                else:
                    deps.append(dep.def_path)
            out.append({"name": stage.name, "cmd": stage.cmd, "deps": deps, "params": params})
    return out


def stage_outputs(repo: Path) -> list[tuple[str, str]]:
    """(stage, path) for every out, metric and plot of every stage of ``repo``'s dvc.yaml (expanded)."""
    from dvc.repo import Repo
    with Repo(str(repo)) as r:
        return [(stage.name, out.def_path.rstrip("/")) for stage in _stages_of(r, repo, "dvc.yaml")
                for out in stage.outs]


RESULT_FOLDERS = ("metrics", "reports")


def orphan_results(repo: Path) -> list[str]:
    """Files under metrics/ and reports/ that no stage of dvc.yaml writes (e.g. left behind by a removed sweep
    candidate): they would show in `dvc metrics show` and in directory deps although no `dvc repro` makes them."""
    from dvc.repo import Repo
    with Repo(str(repo)) as r:
        outs = [out.def_path.rstrip("/") for stage in _stages_of(r, repo, "dvc.yaml") for out in stage.outs]
    problems = []
    for folder in RESULT_FOLDERS:
        for path in sorted((repo / folder).rglob("*")):
            rel = path.relative_to(repo).as_posix()
            if path.is_file() and path.name != ".gitignore" and not any(rel == o or rel.startswith(o + "/")
                                                                          for o in outs):
                problems.append(f"{rel}: no stage of dvc.yaml writes it")
    return problems


def _git_tracked(repo: Path) -> set[str]:
    import subprocess
    files = subprocess.run(["git", "ls-files"], cwd=repo, capture_output=True, text=True, check=True).stdout.split()
    return set(files)


def lock_problems(repo: Path) -> list[str]:
    """What `dvc status` finds changed in ``repo`` among the files git holds: a committed result (metrics, tables,
    figures, the report) that differs from its hash in dvc.lock, a committed dep (code, params) that changed since
    the lock was written, or a changed command. Outputs kept in DVC's cache (runs/, logs/, data/) are absent from a
    fresh clone and are not this check's business."""
    import json
    import os
    import subprocess
    tracked = _git_tracked(repo)
    dirs = {str(Path(f).parent.as_posix()) for f in tracked}
    dirs |= {d.rsplit("/", i)[0] for d in list(dirs) for i in range(1, d.count("/") + 1)}

    def committed(path: str) -> bool:
        path = path.rstrip("/")
        return path in tracked or path in dirs

    env = {**os.environ, "DVC_NO_ANALYTICS": "1"}
    res = subprocess.run([sys.executable, "-m", "dvc", "status", "--json"], cwd=repo, capture_output=True,
                         text=True, env=env)
    if res.returncode != 0:
        return [f"dvc status failed: {res.stderr.strip()}"]
    problems = []
    for stage, entries in json.loads(res.stdout or "{}").items():
        for entry in entries:
            if isinstance(entry, str):                     # "changed checksum", "changed command", ...
                problems.append(f"{stage}: {entry}")
                continue
            for kind, changes in entry.items():
                if not isinstance(changes, dict):
                    problems.append(f"{stage}: {kind} {changes}")
                    continue
                for path, state in changes.items():
                    if committed(path):
                        problems.append(f"{stage}: {kind} {path}: {state}")
    return problems


def stale_lock_stages(repo: Path, dvcfile: str = "dvc.yaml") -> list[str]:
    """Stages that ``repo``'s dvc.lock records but its dvc.yaml no longer has (a renamed or removed stage or sweep
    member). DVC never drops them, and it parses and rewrites the whole lock after every stage it runs."""
    lock = Path(repo) / Path(dvcfile).with_suffix(".lock")
    if not lock.is_file():
        return []
    names = {record["name"] for record in stage_records(repo, dvcfile)}
    recorded = (yaml.safe_load(lock.read_text()) or {}).get("stages", {})
    return [name for name in recorded if name not in names]


def prune_lock(repo: Path, dvcfile: str = "dvc.yaml") -> list[str]:
    """Drop :func:`stale_lock_stages` from the lock through DVC's own YAML round trip (its formatting kept)."""
    from dvc.utils.serialize import modify_yaml
    stale = stale_lock_stages(repo, dvcfile)
    if stale:
        with modify_yaml(Path(repo) / Path(dvcfile).with_suffix(".lock")) as data:
            for name in stale:
                del data["stages"][name]
    return stale


def audit_records(folder: Path) -> list[dict]:
    """The per-process file records of tests/audit/sitecustomize.py (one JSON per process) in ``folder``."""
    import json
    return [json.loads(p.read_text()) for p in sorted(Path(folder).glob("*.json"))]


# Files a stage may touch without declaring them: its own resume scratch (not a DVC output by design,
# nerfpipe.training.checkpoints), DVC's and git's internals, and Python's own (code deps are checked separately).
UNDECLARED_OK = ("checkpoints/", ".dvc/", ".git/")
IGNORE_FILES = (".gitignore", ".dvcignore")      # read by DVCLive's and DVC's repository scans


def undeclared_files(repo: Path, records: list[dict], stages: list[dict] | None = None) -> tuple[list[str], set[str]]:
    """Repository files a stage process read that are neither its deps (params.yaml for its params) nor its outs,
    and files it wrote that are not its outs; and the names of the stages the records matched. ``stages``: the
    records of :func:`stage_records` with their outs (default: ``repo``'s dvc.yaml)."""
    repo = Path(repo).resolve()
    if stages is None:
        outs: dict[str, list[str]] = {}
        for name, out in stage_outputs(repo):
            outs.setdefault(name, []).append(out)
        stages = [{**s, "outs": outs.get(s["name"], [])} for s in stage_records(repo)]
    by_cmd = {s["cmd"].removeprefix("python -m ").strip(): s for s in stages}
    problems, seen = [], set()
    for rec in records:
        script = Path(rec["argv"][0])
        if script.parent.name != "stages" or script.suffix != ".py":
            continue                                        # DVC itself, git, pip, ...
        cmd = " ".join([f"stages.{script.stem}", *rec["argv"][1:]])
        stage = by_cmd.get(cmd)
        if stage is None:
            problems.append(f"a process ran {cmd!r}, the command of no stage")
            continue
        seen.add(stage["name"])
        declared = [d.rstrip("/") for d in (*stage["deps"], *stage["outs"])]
        for item in rec["opened"]:
            try:
                rel = Path(item["path"]).resolve().relative_to(repo).as_posix()
            except ValueError:
                continue                                    # outside the repository
            if rel.endswith((".py", ".pyc")) or rel.startswith(UNDECLARED_OK) or Path(rel).name in IGNORE_FILES:
                continue
            name = Path(rel).name
            if item["write"] and name.startswith(".") and name.endswith(".tmp"):    # an atomic write's temporary
                rel = str(Path(rel).with_name(name[1:].rsplit(".", 2)[0]))          # file: .<name>.<random>.tmp
            if rel == "params.yaml" and stage["params"]:
                continue
            allowed = [o.rstrip("/") for o in stage["outs"]] if item["write"] else declared
            if not any(rel == d or rel.startswith(d + "/") for d in allowed):
                problems.append(f"{stage['name']}: {'wrote' if item['write'] else 'read'} {rel}, which is not "
                                f"{'an out' if item['write'] else 'a dep or an out'} of the stage")
    return problems, seen


def _script(cmd: str) -> tuple[str, list[str]]:
    argv = shlex.split(cmd)
    if argv[:2] != ["python", "-m"]:
        raise AssertionError(f"cmd {cmd!r}: expected 'python -m stages.<name> ...' (so the workspace's nerfpipe "
                             f"is imported)")
    return argv[2], argv[3:]


def _covered(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d.rstrip("/") + "/") for d in deps)


def dependency_problems(repo: Path) -> list[str]:
    """Code files a stage imports but does not depend on, and nerfpipe deps it does not import."""
    problems = []
    repo = Path(repo).resolve()
    for rec in stage_records(repo):
        module, _ = _script(rec["cmd"])
        script = repo.joinpath(*module.split(".")).with_suffix(".py")
        needed = [f"stages/{script.name}"] + [str(p.relative_to(repo)) for p in import_closure(script, repo)]
        for path in needed:
            if not _covered(path, rec["deps"]):
                problems.append(f"{rec['name']}: imports {path} but no dep covers it")
        for dep in rec["deps"]:
            if dep.startswith("nerfpipe") and not any(_covered(p, [dep]) for p in needed):
                problems.append(f"{rec['name']}: depends on {dep}, which its script never imports")
    return problems


def _under(path: str, prefix: str) -> bool:
    return path == prefix or path.startswith(prefix + ".")


def params_problems(repo: Path) -> list[str]:
    """Params a stage reads but does not declare, and declared params it never reads."""
    repo = Path(repo).resolve()
    params = yaml.safe_load((repo / "params.yaml").read_text())
    problems = []
    for rec in stage_records(repo):
        module_name, argv = _script(rec["cmd"])
        module = _load_script(repo.joinpath(*module_name.split(".")).with_suffix(".py"))
        args = module.parser().parse_args(argv)
        recorder = RecordingMapping(params)
        module.configure(recorder, args)
        reads, declared = recorder.reads, rec["params"]
        for read in sorted(reads):
            if not any(_under(read, d) for d in declared):
                problems.append(f"{rec['name']}: reads {read} but does not declare it in params")
        for d in declared:
            if not any(_under(r, d) for r in reads):
                problems.append(f"{rec['name']}: declares {d} but never reads it")
    return problems


def _load_script(path: Path):
    """The stage module at ``path`` (of this repo or of a copy), loaded under a private name."""
    spec = importlib.util.spec_from_file_location(f"_stage_{abs(hash(str(path)))}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module      # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------------------------------------------- writing the deps

def code_deps(repo: Path, script: Path) -> list[str]:
    """The code deps a stage running ``script`` needs: the script, and its nerfpipe import closure with every folder
    whose modules it imports all (recursively) given as the folder; single files elsewhere."""
    repo = Path(repo).resolve()
    files = {p.relative_to(repo).as_posix() for p in import_closure(script, repo)}
    folders = sorted({Path(f).parent.as_posix() for f in files if Path(f).parent.as_posix() != "nerfpipe"},
                     key=lambda d: d.count("/"))
    whole = []
    for folder in folders:
        if any(folder == w or folder.startswith(w + "/") for w in whole):
            continue
        modules = {p.relative_to(repo).as_posix() for p in (repo / folder).rglob("*.py") if runs_code(p.resolve())}
        if modules <= files:
            whole.append(folder)
    kept = [f for f in files if not any(f.startswith(w + "/") for w in whole)]
    return [script.relative_to(repo).as_posix()] + sorted(kept + whole)


def write_deps(repo: Path) -> list[str]:
    """Rewrite the code deps (``stages/`` and ``nerfpipe/`` lines) of every stage of ``repo``'s dvc.yaml to
    :func:`code_deps`; other deps keep their place. Returns the stages whose deps changed."""
    repo = Path(repo).resolve()
    lines = (repo / "dvc.yaml").read_text().splitlines()
    out, changed, i = [], [], 0
    stage, module = None, None
    while i < len(lines):
        line = lines[i]
        header = _STAGE.match(line)
        if header:
            stage, module = header.group(1), None
        cmd = _CMD.match(line)
        if cmd:
            module = cmd.group(1)
        dep = _CODE_DEP.match(line)
        if dep and module is not None:
            indent, block = dep.group(1), []
            while i < len(lines) and _CODE_DEP.match(lines[i]):
                block.append(lines[i].strip()[2:])
                i += 1
            new = code_deps(repo, repo.joinpath(*module.split(".")).with_suffix(".py"))
            if block != new:
                changed.append(stage)
            out += [f"{indent}- {d}" for d in new]
            continue
        out.append(line)
        i += 1
    (repo / "dvc.yaml").write_text("\n".join(out) + "\n")
    return changed


# ------------------------------------------------------------------------------------------------------- profiles

PROFILES = "profiles"
PROFILE_HEADER = """# Generated from the repository's dvc.yaml by `python -m tests.dvc_checks --write-deps` (edit that one): the same
# stages, run in this folder with this folder's params.yaml, so every output (data/, runs/, metrics/, reports/, the
# lock) lands here; the code is the repository's, {up} up (PYTHONPATH), and the code deps point there.
"""


def profile_dirs(repo: Path) -> list[Path]:
    """The pipeline's profiles: the folders under profiles/ that hold a params.yaml."""
    return sorted(p.parent for p in (Path(repo) / PROFILES).glob("*/params.yaml"))


def profile_pipeline(root: str, up: str) -> str:
    """The root dvc.yaml's text as a profile ``up`` (e.g. ``../..``) below the root runs it: its stage commands
    find the code through PYTHONPATH and its code deps point up; every other path stays the profile's own."""
    body = root[root.index("\nstages:") + 1:]
    lines = []
    for line in body.splitlines():
        line = re.sub(r"^(\s+)cmd: python -m ", rf"\1cmd: PYTHONPATH={up} python -m ", line)
        line = re.sub(r"^(\s+)- (stages|nerfpipe)/", rf"\1- {up}/\2/", line)
        lines.append(line)
    return PROFILE_HEADER.format(up=up) + "\n" + "\n".join(lines) + "\n"


def profile_up(repo: Path, profile: Path) -> str:
    return "/".join([".."] * len(Path(profile).resolve().relative_to(Path(repo).resolve()).parts))


def profile_problems(repo: Path) -> list[str]:
    """Profiles whose dvc.yaml is not the root's as :func:`profile_pipeline` writes it."""
    repo = Path(repo).resolve()
    root = (repo / "dvc.yaml").read_text()
    problems = []
    for profile in profile_dirs(repo):
        path = profile / "dvc.yaml"
        if not path.is_file() or path.read_text() != profile_pipeline(root, profile_up(repo, profile)):
            problems.append(f"{path.relative_to(repo)}: not the root dvc.yaml's stages (python -m tests.dvc_checks "
                            f"--write-deps rewrites it)")
    return problems


def write_profiles(repo: Path) -> list[str]:
    """Rewrite every profile's dvc.yaml from the root's; returns the profiles whose file changed."""
    repo = Path(repo).resolve()
    root = (repo / "dvc.yaml").read_text()
    changed = []
    for profile in profile_dirs(repo):
        path, new = profile / "dvc.yaml", profile_pipeline(root, profile_up(repo, profile))
        if not path.is_file() or path.read_text() != new:
            path.write_text(new)
            changed.append(str(profile.relative_to(repo)))
    return changed


_STAGE = re.compile(r"^  ([a-z_0-9]+):\s*$")
_CMD = re.compile(r"^\s+cmd: python -m (stages\.[a-z_0-9]+)")
_CODE_DEP = re.compile(r"^(\s+)- (?:stages|nerfpipe)/")


USAGE = """usage: python -m tests.dvc_checks --write-deps   (rewrites the code deps of dvc.yaml and the profiles')
       python -m tests.dvc_checks --lock          (the committed results and deps match dvc.lock)
       python -m tests.dvc_checks --prune-lock    (drops the lock entries of stages dvc.yaml no longer has)"""


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[1]
    if sys.argv[1:] == ["--write-deps"]:
        print("code deps rewritten:", ", ".join(write_deps(root)) or "none")
        print("profiles rewritten:", ", ".join(write_profiles(root)) or "none")
    elif sys.argv[1:] == ["--prune-lock"]:
        for folder in [root, *profile_dirs(root)]:
            dvcfile = (folder / "dvc.yaml").relative_to(root).as_posix()
            print(f"{dvcfile}: dropped {len(prune_lock(root, dvcfile))} stale lock entries")
    elif sys.argv[1:] == ["--lock"]:
        found = lock_problems(root)
        print("\n".join(found) or "dvc.lock matches every committed result and dep")
        sys.exit(1 if found else 0)
    else:
        sys.exit(USAGE)
