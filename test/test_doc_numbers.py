"""What the README and docs/ quote is what the code does now (issue 19.14): the outputs the README shows for its cheap
commands, the shape of a recording of its demo run, the scenario facts its comments state, the tables that restate
the code's vocabularies (fault kinds, fault keys), channel names the examples read, the default the `score` help
names, and every figure the docs show has a generator in scripts/make_doc_figures.py.

Numbers are compared with a tolerance from their printed precision: half a unit of the last printed digit plus a
relative 1e-6 against the command's unrounded value (its --json), so another CPU's last bits cannot fail them.
"""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
README = (REPO / "README.md").read_text(encoding="utf-8")
DOCS = {p.name: p.read_text(encoding="utf-8") for p in sorted((REPO / "docs").glob("*.md"))}


def bash_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", text, flags=re.S)


def commands(text: str) -> list[tuple[str, str]]:
    """(command, its trailing comment) of every command line of the bash blocks, continuation lines joined."""
    out = []
    for block in bash_blocks(text):
        for line in block.replace("\\\n", " ").splitlines():
            if line.strip() and not line.lstrip().startswith("#"):
                cmd, _, comment = line.partition("  #")
                out.append((" ".join(cmd.split()), comment.strip()))
    return out


def quoted_output(text: str, command: str) -> list[str]:
    """The '# ...' lines right after the line `command` in a bash block (what the README says it prints)."""
    for block in bash_blocks(text):
        lines = block.splitlines()
        for i, line in enumerate(lines):
            if line.strip() == command:
                out = []
                for following in lines[i + 1:]:
                    if not following.startswith("# "):
                        break
                    out.append(following[2:])
                return out
    raise AssertionError(f"the README has no line {command!r}")


def run_cli(*args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", *args], capture_output=True, text=True, cwd=REPO,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def agrees(printed: str, value: float) -> bool:
    """`printed` (a decimal as the README shows it) is `value` rounded to its digits, within a relative 1e-6."""
    decimals = len(printed.partition(".")[2])
    return abs(float(printed) - value) <= 0.5 * 10.0 ** -decimals + 1e-6 * abs(value)


def test_agrees_is_half_a_unit_of_the_last_digit():
    assert agrees("40.75", 40.754) and agrees("40.75", 40.7450001) and not agrees("40.75", 40.7551)
    assert agrees("0.0297", 0.02974) and not agrees("0.0297", 0.02976)


# --- the README's `gear-rig modal --modes 3` -----------------------------------------------------------------------

def test_the_readme_modal_table_is_what_modal_prints():
    quoted = quoted_output(README, ".venv/bin/gear-rig modal --modes 3")
    header, rows = quoted[0], quoted[1:]
    assert len(rows) == 3
    text = run_cli("modal", "--modes", "3").splitlines()
    assert header.rstrip() == text[1].rstrip()   # after the rig's summary line
    modes = json.loads(run_cli("modal", "--modes", "3", "--json"))["modes"]
    assert len(modes) == 3
    for row, mode in zip(rows, modes, strict=True):
        index, freq, zeta, kind, coupling, whirl, shaft = row.split()[:7]
        assert int(index) == mode["index"]
        assert agrees(freq, mode["frequency_hz"]), (row, mode["frequency_hz"])
        assert agrees(zeta, mode["damping_ratio"]), (row, mode["damping_ratio"])
        assert (kind, coupling, whirl, shaft) == (mode["kind"], mode["coupling"], mode["whirl"],
                                                  mode["dominant_shaft"]), row


# --- the README's recording of the demo run ----------------------------------------------------------------------

def readme_sim_record_command() -> dict:
    sim = [c for c, _ in commands(README) if c.startswith(".venv/bin/gear-rig sim ") and "record:=out/run.mcap" in c]
    assert len(sim) == 1, sim
    return dict(re.findall(r"-p (\w+):=(\S+)", sim[0]))


@pytest.fixture(scope="module")
def node_engine():
    """The engine the node builds for the README's recorded run: its default parameters, the README's."""
    from gear_rig import engine as api
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config
    from gear_rig.ros import params

    given = readme_sim_record_command()
    p = params.SimParams(**{name: spec.default for name, spec in params.PARAMETERS.items()})
    p = dataclasses.replace(p, scenario=str(REPO / given["scenario"]), duration_s=float(given["duration_s"]))
    model = assemble(load_config(params.default_config_path()))
    scenario = api.load_scenario(p.scenario)
    params.check_scenario(scenario, model, p)
    return p, api.Engine(model, params.engine_settings(api, p, scenario), seed=p.seed)


def test_the_readme_load_run_shape_is_the_recorded_run(node_engine):
    p, engine = node_engine
    quoted = quoted_output(README, '.venv/bin/python -c "from gear_rig.recording import load_run; '
                                   "r = load_run('out/run.mcap'); print(r.samples.shape)\"")
    assert len(quoted) == 1
    n_samples, n_channels = map(int, re.fullmatch(r"\((\d+), (\d+)\)", quoted[0].strip()).groups())
    given = readme_sim_record_command()
    assert set(given) == {"scenario", "duration_s", "record"}   # the rest (the rate) at the node's defaults
    assert n_samples == round(p.duration_s * p.sample_rate_hz)
    n_engine = len(engine.channels)
    assert n_channels == n_engine                              # time is the first of them, as in load_run
    assert engine.channels[0].name == "time"


def test_the_readme_record_command_is_what_run_sh_does():
    given = readme_sim_record_command()
    run_sh = (REPO / "scripts" / "run.sh").read_text(encoding="utf-8")
    for name, value in given.items():
        assert f"-p {name}:={value}" in run_sh, name


# --- scenario and fleet facts the README states ------------------------------------------------------------------

def test_the_readme_bearing_spall_is_its_scenario():
    from gear_rig.engine import load_scenario

    (cmd, comment), = [(c, m) for c, m in commands(README) if "config/scenarios/bearing_outer.yaml" in c]
    m = re.fullmatch(r"(\d+) rpm, (\d+) N m, a ([\d.]+) mm outer-race spall on (\w+) from t = ([\d.]+) s", comment)
    assert m, comment
    rpm, torque, size_mm, bearing, onset_s = m.groups()
    scenario = load_scenario(REPO / "config" / "scenarios" / "bearing_outer.yaml")
    start = scenario.events[0]
    assert start.time_s == 0.0
    assert start.speed_rad_s * 30.0 / 3.141592653589793 == pytest.approx(float(rpm), rel=1e-12)
    assert start.torque_n_m == float(torque)
    (event,) = [e for e in scenario.events if e.faults is not None]
    assert event.time_s == float(onset_s)
    (defect,) = event.faults.bearing_defects
    assert (defect.bearing, defect.kind, defect.size_mm) == (bearing, "outer", float(size_mm))


def test_the_readme_fleet_size_is_the_example_spec():
    from gear_rig.dataset.spec import expected_runs, load_spec

    n = expected_runs(load_spec(REPO / "config" / "datasets" / "example.yaml"))
    assert f"The example fleet ({n} runs" in README
    assert f"{n} runs; 1500 and" in DOCS["cm.md"].replace("\n", " ")


def fm4_readme() -> dict:
    table = README[README.index("| fault, sizes |"):]
    head = [c.strip() for c in table.splitlines()[0].strip("|").split("|")][1:]
    out = {}
    for line in table.splitlines()[2:4]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        kind = "tooth_chip" if cells[0].startswith("chip") else "tooth_crack"
        for point, value in zip(head, cells[1:], strict=True):
            out[(kind, point.replace(",", ""))] = value
    return out


def fm4_cm_md() -> dict:
    text = DOCS["cm.md"]
    table = text[text.index("| operating point | tooth_crack gear1 | tooth_chip gear3 |"):]
    out = {}
    for line in table.splitlines()[2:6]:
        point, crack, chip = (c.strip() for c in line.strip("|").split("|"))
        out[("tooth_crack", point.replace(",", ""))] = crack
        out[("tooth_chip", point.replace(",", ""))] = chip
    return out


def test_the_readme_fm4_table_is_docs_cm_md_s():
    """Both quote one `gear-rig score` of the example fleet (scripts/make_doc_figures.py keeps its tables): a
    refresh of one must be a refresh of the other."""
    readme, cm = fm4_readme(), fm4_cm_md()
    assert len(readme) == 6
    for key, value in readme.items():
        assert cm[key] == value, key


# --- tables that restate the code ---------------------------------------------------------------------------------

def table_row(text: str, key: str) -> str:
    rows = [line for line in text.splitlines() if line.startswith("|") and f"`{key}`" in line.split("|")[1]]
    assert len(rows) == 1, (key, rows)
    return rows[0]


def test_docs_ros_md_faults_row_names_every_fault_key():
    from gear_rig.engine.faults import Faults

    row = table_row(DOCS["ros.md"], "faults")
    missing = [f.name for f in dataclasses.fields(Faults) if f"`{f.name}`" not in row]
    assert not missing, f"docs/ros.md's faults row lacks {missing}"


def test_docs_datasets_md_fault_table_is_fault_kinds():
    from gear_rig.dataset.faults import FAULT_KINDS

    text = DOCS["datasets.md"]
    for name, kind in FAULT_KINDS.items():
        row = table_row(text, name)
        bounds = f"[{kind.size_min:g}, {kind.size_max:g}{')' if kind.max_open else ']'}"
        assert bounds in row and f"({kind.unit})" in row, (name, bounds, row)
        target = "stage1.planet1" if kind.target == "planet" else "part"
        ((top, entries),) = kind.to_faults(target, kind.size_min, 0).items()
        assert f"`{top}: [{{" in row, (name, row)
        assert all(k in row for k in entries[0]), (name, sorted(entries[0]), row)


# --- channel names the examples read, and the default `score` names ----------------------------------------------

def example_fleet_channels() -> set[str]:
    spec = yaml.safe_load((REPO / "config" / "datasets" / "example.yaml").read_text(encoding="utf-8"))
    return {"time", *spec["channels"]}


def test_examples_on_the_example_fleet_read_its_channels():
    from gear_rig.cli.score import EPILOG

    have = example_fleet_channels()
    read = re.findall(r'run\.channel\("([^"]+)"\)', DOCS["datasets.md"])
    assert read
    for text in (DOCS["cm.md"], EPILOG, README):
        for line in text.splitlines():
            if "score out/example" in line or "score out/fleet" in line:
                read += re.findall(r"--channel (\S+?)\]?(?:\s|$)", line)
    missing = sorted(set(read) - have)
    assert not missing, f"examples read {missing}, which config/datasets/example.yaml does not record"


def test_the_score_help_names_the_default_channel_score_picks(node_engine):
    from gear_rig.cli import build_parser
    from gear_rig.dataset.scoring import default_channel
    from gear_rig.model.config_load import load_config
    from gear_rig.ros import params

    _, engine = node_engine
    names = [c.name for c in engine.channels]
    config = load_config(params.default_config_path())   # the node's built-in rig, that of the example fleet
    picked = {shaft.name: default_channel(config, shaft.name, names) for shaft in config.shafts}
    axes = {name.rsplit(".", 1)[1] for name in picked.values() if name}
    assert len(axes) == 1, picked
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices["score"]
    help_text = " ".join(sub.format_help().split())
    assert f"default: the {axes.pop()} accelerometer on each shaft's first bearing" in help_text


# --- figures ------------------------------------------------------------------------------------------------------

def listed_figures() -> set[str]:
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "make_doc_figures.py"), "--list"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return {line.split()[0] for line in proc.stdout.splitlines() if line.strip()}


def shown_figures() -> dict[str, set[str]]:
    """Every PNG the README and docs/*.md show or name as docs/img/..., by file."""
    out = {}
    for path, text in [(REPO / "README.md", README), *((REPO / "docs" / n, t) for n, t in DOCS.items())]:
        names = set(re.findall(r"(?<![\w/])(?:docs/)?img/([A-Za-z0-9_.-]+\.png)", text))
        for target in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", text):
            resolved = (path.parent / target).resolve()
            assert resolved.parent == REPO / "docs" / "img", f"{path.name} shows {target}, outside docs/img"
            names.add(resolved.name)
        out[path.name] = names
    return out


def test_every_figure_the_docs_show_exists_and_has_a_generator():
    listed = listed_figures()
    shown = shown_figures()
    assert sum(map(len, shown.values())) > 20
    for doc, names in shown.items():
        missing = sorted(n for n in names if not (REPO / "docs" / "img" / n).is_file())
        assert not missing, f"{doc} shows {missing}, which docs/img does not have"
        unlisted = sorted(names - listed)
        assert not unlisted, f"{doc} shows {unlisted}, which scripts/make_doc_figures.py cannot make"
    in_img = {p.name for p in (REPO / "docs" / "img").glob("*.png")}
    assert in_img - listed == set(), f"docs/img holds figures no generator makes: {sorted(in_img - listed)}"
    assert listed - in_img == set(), f"make_doc_figures.py lists figures docs/img lacks: {sorted(listed - in_img)}"
