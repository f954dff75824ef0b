"""The layers the package tree shows are the layers the imports keep: a module imports only its own folder and the
folders below it (docs/ARCHITECTURE.md), fields know no rays, the renderer knows no fields, and no module but
nerfpipe/pipeline/paths.py names an output folder."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import REPO

# bottom to top; folders of one rank never import each other
LAYERS = {"core": 0, "nerf": 1, "image": 1, "config": 2, "data": 3, "scenes": 4, "training": 4, "evaluation": 4,
          "fit2d": 5, "guided": 5, "reporting": 6, "pipeline": 7}
# within the NeRF layer (nerfacc's split): fields and the renderer meet only in the model
NEVER = {"nerfpipe/nerf/fields": ("nerfpipe.nerf.render", "nerfpipe.nerf.cameras", "nerfpipe.nerf.pixel_samplers",
                                  "nerfpipe.nerf.model"),
         "nerfpipe/nerf/render": ("nerfpipe.nerf.fields", "nerfpipe.nerf.model", "nerfpipe.nerf.pixel_samplers")}


def _imports(path: Path, package_root: Path) -> set[str]:
    rel = path.relative_to(package_root.parent).with_suffix("")
    parts = list(rel.parts)
    package = ".".join(parts[:-1]) if parts[-1] != "__init__" else ".".join(parts[:-1])
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                found.add(".".join(base + ([node.module] if node.module else [])))
            else:
                found.add(node.module or "")
                found |= {f"{node.module}.{a.name}" for a in node.names}
    return {name for name in found if name == "nerfpipe" or name.startswith("nerfpipe.")}


def layer_problems(package_root: Path, layers: dict[str, int] = LAYERS) -> list[str]:
    """Imports that run up (or sideways) the layers, and modules outside every layer."""
    problems = []
    for path in sorted(package_root.rglob("*.py")):
        rel = path.relative_to(package_root).as_posix()
        own = rel.split("/")[0] if "/" in rel else None
        if own is None and rel != "__init__.py":
            problems.append(f"nerfpipe/{rel}: a module outside every layer (put it in one of {', '.join(layers)})")
            continue
        if own is not None and own not in layers:
            problems.append(f"nerfpipe/{own}: a folder that is no layer (add it to docs/ARCHITECTURE.md and LAYERS)")
            continue
        rank = 0.5 if own is None else layers[own]     # the package root may set up core only
        for name in sorted(_imports(path, package_root)):
            target = name.split(".")[1] if name.count(".") else None
            if target is None or target not in layers or target == own:
                continue
            if layers[target] >= rank:
                problems.append(f"nerfpipe/{rel} imports {name}: layer {target} (rank {layers[target]}) is not below "
                                f"{own or 'the package root'} (rank {rank})")
        for folder, banned in NEVER.items():
            if f"nerfpipe/{rel}".startswith(folder + "/"):
                for name in _imports(path, package_root):
                    if name.startswith(banned):
                        problems.append(f"nerfpipe/{rel} imports {name}: {folder} must not know it")
    return problems


def test_no_module_imports_a_layer_above_its_own():
    assert layer_problems(REPO / "nerfpipe") == []


def test_an_upward_import_is_caught(tmp_path):
    root = tmp_path / "nerfpipe"
    for layer in ("core", "training", "evaluation", "nerf/render"):
        (root / layer).mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "core" / "runtime.py").write_text("import torch\n")
    (root / "training" / "trainer.py").write_text("from nerfpipe.core import runtime\n")
    (root / "evaluation" / "scoring.py").write_text("from nerfpipe.training.trainer import train_nerf\n")
    (root / "nerf" / "render" / "renderer.py").write_text("from nerfpipe.nerf.fields import make_field\n")
    (root / "stray.py").write_text("")
    problems = layer_problems(root)
    assert any(p.startswith("nerfpipe/evaluation/scoring.py imports nerfpipe.training.trainer") for p in problems)
    assert any("nerfpipe/nerf/render must not know it" in p for p in problems)
    assert any(p.startswith("nerfpipe/stray.py: a module outside every layer") for p in problems)
    assert not any("training/trainer.py" in p for p in problems)          # core is below training


# an output path as a string literal ("runs/...", Path("metrics")) anywhere but the paths module
_OUTPUTS = ("data", "runs", "logs", "metrics", "reports", "checkpoints")
_OUTPUT_PATH = re.compile(rf"^(?:{'|'.join(_OUTPUTS)})/")


def _output_literals(tree: ast.AST) -> list[ast.Constant]:
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef)) and n.body
                  and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    path_args = {id(a) for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "Path"
                 for a in n.args}
    return [n for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in docstrings and (_OUTPUT_PATH.match(n.value) or (n.value in _OUTPUTS and id(n) in path_args))]


@pytest.mark.parametrize("folder", ["nerfpipe", "stages"])
def test_only_the_paths_module_names_output_folders(folder):
    found = []
    for path in sorted((REPO / folder).rglob("*.py")):
        if path.as_posix().endswith("nerfpipe/pipeline/paths.py"):
            continue
        found += [f"{path.relative_to(REPO)}:{n.lineno}: {n.value!r}" for n in _output_literals(ast.parse(path.read_text()))]
    assert found == []


def test_an_output_path_typed_outside_the_paths_module_is_caught():
    tree = ast.parse('"""see runs/x"""\nA = Path("metrics") / "static"\nB = "reports/tables/x.csv"\nC = row["runs"]\n')
    assert sorted(n.value for n in _output_literals(tree)) == ["metrics", "reports/tables/x.csv"]
