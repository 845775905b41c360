"""Regenerate the figures of docs/img/ (the README's and the docs') from the commands and scripts that draw them, so
that a figure cannot drift from what its command makes.

    .venv/bin/python scripts/make_doc_figures.py --list                  # figure -> generator, nothing run
    .venv/bin/python scripts/make_doc_figures.py --only campbell.png     # one figure (repeat --only for more)
    .venv/bin/python scripts/make_doc_figures.py                         # every figure: slow (the example fleet,
                                                                         # the forced responses, the demo run)
    options: --out DIR (default docs/img), --work DIR (default out/doc_figures)

Each generator is a `gear-rig` command or a script of scripts/, run in a subprocess from the repository root with
this checkout's gear_rig first on PYTHONPATH. It writes into its own work directory (WORK/<generator>/, cleared
first and kept afterwards: the example fleet's score tables, which the README and docs/cm.md quote, are in
WORK/score/score/); then the figures asked for are copied into --out. A generator that draws several figures runs
once for all of those asked for. test/test_doc_numbers.py checks that every figure the README and docs/ show is
listed here.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER_RIG = ROOT / "config" / "three_shaft_rig.yaml"
CLI = (sys.executable, "-m", "gear_rig.cli")


@dataclass(frozen=True)
class Generator:
    """name: its work directory; figures: docs/img name -> the file it writes, relative to its work directory;
    steps: commands ("{work}" stands for the work directory; a leading "gear-rig" for the CLI, a leading
    "scripts/..." for that script) or ("variant", file, edit): the paper's rig file with `edit` applied, written
    into the work directory (for the commands that take a rig file)."""

    name: str
    figures: dict
    steps: tuple

    def describe(self) -> str:
        return "; ".join(" ".join(s) if s[0] != "variant" else f"{{work}}/{s[1]} = {s[2].__doc__}"
                         for s in self.steps)


def _rigid_housing(doc: dict) -> None:
    """the paper's rig with its housing rigid (the seed's rig)"""
    doc.pop("housing", None)


def _paper_element(doc: dict) -> None:
    """the paper's rig with the seed's mesh element on every mesh (element: paper)"""
    for mesh in doc["meshes"]:
        mesh["element"] = "paper"


def _one_sgn(doc: dict) -> None:
    """the paper's rig with one sgn per condition (drive.mesh_sign_convention: paper)"""
    doc["drive"]["mesh_sign_convention"] = "paper"


def _script_figures(script: str, *names: str) -> Generator:
    return Generator(Path(script).stem, {n: n for n in names}, (("scripts/" + script, "--out", "{work}"),))


GENERATORS = (
    Generator("demo", {"demo_spectrogram.png": "report/spectrogram.png"}, (
        ("gear-rig", "simulate", "--scenario", "config/scenarios/demo.yaml", "--duration", "12",
         "--out", "{work}/run.mcap"),   # the session of scripts/run.sh, offline (the same scenario, rig and rate)
        ("gear-rig", "report", "{work}/run.mcap", "--plot", "{work}/report"))),
    Generator("mode_shapes", {"mode_shapes.png": "mode_shapes.png"}, (
        ("variant", "rigid_housing.yaml", _rigid_housing),
        ("gear-rig", "modal", "{work}/rigid_housing.yaml", "--modes", "3", "--plot", "{work}/mode_shapes.png"))),
    Generator("campbell", {"campbell.png": "campbell.png"}, (
        ("gear-rig", "campbell", "--max-rpm", "12000", "--plot", "{work}/campbell.png"),)),
    Generator("conditions", {"conditions.png": "conditions.png"}, (
        ("gear-rig", "conditions", "--plot", "{work}/conditions.png"),)),
    Generator("conditions_paper_element", {"conditions_paper_element.png": "conditions_paper_element.png"}, (
        ("variant", "paper_element.yaml", _paper_element),
        ("gear-rig", "conditions", "{work}/paper_element.yaml", "--plot", "{work}/conditions_paper_element.png"))),
    Generator("conditions_one_sgn", {"conditions_one_sgn.png": "conditions_one_sgn.png"}, (
        ("variant", "one_sgn.yaml", _one_sgn),
        ("gear-rig", "conditions", "{work}/one_sgn.yaml", "--plot", "{work}/conditions_one_sgn.png"))),
    Generator("stiffness_sweep", {"stiffness_sweep.png": "stiffness_sweep.png"}, (
        ("gear-rig", "sweep", "--mesh-stiffness", "1e5", "1e10", "21", "--plot", "{work}/stiffness_sweep.png"),)),
    Generator("stiffness_grid", {"stiffness_grid.png": "stiffness_grid.png"}, (
        ("gear-rig", "sweep", "--mesh-stiffness", "1e5", "1e10", "11", "--grid", "--plot",
         "{work}/stiffness_grid.png"),)),
    Generator("response_both", {"response_both.png": "response_both.png"}, (
        ("gear-rig", "response", "--rpm", "100", "10000", "500", "--torque", "100", "--plot",
         "{work}/response_both.png", "--orbits", "3000"),)),
    _script_figures("plot_response_comparisons.py", "response_te_vs_unbalance.png", "response_mesh_damping.png"),
    Generator("housing_calibration", {"housing_1x_velocity.png": "housing_1x_velocity.png"}, (
        ("scripts/housing_calibration.py", "--plot", "{work}/housing_1x_velocity.png"),)),
    _script_figures("plot_mesh_physics.py", "tvms.png", "crack_spectra.png", "torque_step_separation.png",
                    "spur_jump.png"),
    _script_figures("plot_housing_bearings.py", "bearing_spectra.png", "bearing_envelopes.png",
                    "mounted_resonance.png"),
    _script_figures("plot_drive.py", "drive_load_step.png", "drive_order_map.png"),
    _script_figures("plot_planetary_modes.py", "planetary_modes.png"),
    _script_figures("plot_planetary_spectrum.py", "planetary_spectrum.png"),
    Generator("score", {"score_indicator_vs_size.png": "score/indicator_vs_size.png",
                        "score_roc_tooth_chip_gear3.png": "score/roc_tooth_chip_gear3.png",
                        "score_roc_tooth_crack_gear1.png": "score/roc_tooth_crack_gear1.png"}, (
        ("gear-rig", "dataset", "config/datasets/example.yaml", "--out", "{work}/example"),
        ("gear-rig", "score", "{work}/example", "--out", "{work}/score"))),
)
FIGURES = {fig: g for g in GENERATORS for fig in g.figures}


def _argv(step: tuple, work: Path) -> list[str]:
    args = [a.replace("{work}", str(work)) for a in step]
    if args[0] == "gear-rig":
        return [*CLI, *args[1:]]
    if args[0].startswith("scripts/"):
        return [sys.executable, str(ROOT / args[0]), *args[1:]]
    raise ValueError(f"unknown step {step!r}")


def _variant(work: Path, name: str, edit) -> None:
    import yaml
    doc = yaml.safe_load(PAPER_RIG.read_text(encoding="utf-8"))
    edit(doc)
    (work / name).write_text(f"# {edit.__doc__}, made by scripts/make_doc_figures.py\n"
                             + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")


def run_generator(gen: Generator, figures: list[str], out: Path, work_root: Path) -> None:
    """Run `gen` in a fresh WORK/<name>/ and copy `figures` (names of docs/img) into `out`."""
    work = work_root / gen.name
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (str(ROOT), os.environ.get("PYTHONPATH")))),
               MPLBACKEND="Agg")
    t0 = time.monotonic()
    for step in gen.steps:
        if step[0] == "variant":
            _variant(work, step[1], step[2])
            continue
        argv = _argv(step, work)
        print(f"[{gen.name}] {' '.join(argv)}", file=sys.stderr, flush=True)
        if subprocess.run(argv, cwd=ROOT, env=env).returncode != 0:
            raise SystemExit(f"make_doc_figures: {gen.name}: {' '.join(step)} failed")
    out.mkdir(parents=True, exist_ok=True)
    for fig in figures:
        made = work / gen.figures[fig]
        if not made.is_file():
            raise SystemExit(f"make_doc_figures: {gen.name} did not write {made}")
        shutil.copyfile(made, out / fig)
        print(f"wrote {out / fig} ({gen.name}, {time.monotonic() - t0:.0f} s)", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Regenerate the figures of docs/img/ from the code that draws them.")
    ap.add_argument("--list", action="store_true", help="print each figure and its generator, run nothing")
    ap.add_argument("--only", action="append", metavar="NAME", help="make only this figure (e.g. campbell.png)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="where the figures go (docs/img)")
    ap.add_argument("--work", type=Path, default=ROOT / "out" / "doc_figures",
                    help="the generators' work directories (out/doc_figures)")
    args = ap.parse_args(argv)
    if args.list:
        for fig, gen in sorted(FIGURES.items()):
            print(f"{fig:<34} {gen.name}: {gen.describe()}")
        return 0
    wanted = args.only or sorted(FIGURES)
    unknown = [f for f in wanted if f not in FIGURES]
    if unknown:
        print(f"make_doc_figures: unknown figure(s) {unknown}; --list shows them", file=sys.stderr)
        return 2
    for gen in GENERATORS:
        figures = [f for f in gen.figures if f in wanted]
        if figures:
            run_generator(gen, figures, args.out.resolve(), args.work.resolve())
    return 0


if __name__ == "__main__":
    sys.exit(main())
