"""The documentation runs as written: every ```python block of README.md and docs/*.md and
every <pre class="python"> of the packaged FMUs' documentation/index.html is run, and what it
prints must be the ```output / <pre class="output"> block that follows it; every command line
of a ```sh block that starts with ./run.sh or target/release/cosim is run from the
repository's root, and every results table after it (header cell "run") must state what that
command wrote to its summary.json, to the decimals the table prints; the parameter defaults
of docs/fmus.md must be the modelDescriptions' start values.

Conventions the documents follow (so that a stated number cannot escape the check):
- an output block belongs to the last python block before it; "with `NAME = VALUE`" (or
  "and `NAME = VALUE`") in the text between the two runs that block with its line
  `NAME = ...` replaced by `NAME = VALUE`;
- a command's summary.json is read from its `--out DIR` (default: out);
- a results table's first column names runs as cosim labels them (`fig8 mismatch`,
  `fig6/observer nominal`, `sweep:fig8 mismatch`: the worst of every run of that label).
"""
import html
import json
import math
import pathlib
import re
import shlex
import shutil
import subprocess
import sys
import zipfile

import fmpy
import pytest

from conftest import ROOT, dist_fmu

FMUS = ["CranePlant", "CraneController"]
RUNNABLE = ("./run.sh", "target/release/cosim")
# fmpy's own note for an input a simulate_fmu call is not given: fmpy's chatter, not the FMU's.
FMPY_NOTE = re.compile(r"^Warning: missing input for variable ")
FENCE = re.compile(r"^```(\w*)\s*$")


def markdown_files():
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def blocks(text):
    """(kind, body, text before it since the previous block) for each fenced block."""
    out, lines, i, prose = [], text.splitlines(), 0, []
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            prose.append(lines[i])
            i += 1
            continue
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        assert j < len(lines), f"unclosed ``` block at line {i + 1}"
        out.append((m.group(1), "\n".join(lines[i + 1:j]), "\n".join(prose)))
        prose, i = [], j + 1
    return out


def html_blocks(doc):
    out, last = [], 0
    for m in re.finditer(r'<pre class="(\w+)">\n?(.*?)</pre>', doc, re.S):
        out.append((m.group(1), html.unescape(m.group(2)).rstrip("\n"), doc[last:m.start()]))
        last = m.end()
    return out


def fmu_documentation(name):
    with zipfile.ZipFile(dist_fmu(name)) as z:
        return z.read("documentation/index.html").decode()


def examples(kinds_and_texts):
    """(code, expected output lines) for each output block, with its variant applied."""
    found, code = [], None
    for kind, body, prose in kinds_and_texts:
        if kind == "python":
            if code is not None and not code[1]:
                raise AssertionError(f"a python block has no output block after it:\n{code[0][:200]}")
            code = [body, False]
        elif kind == "output":
            assert code is not None, "an output block without a python block before it"
            variant = code[0]
            for assignment in re.findall(r"(?:[Ww]ith|and)\s+`([^`=]+?) = ([^`]+)`", prose):
                name, value = assignment
                pattern = re.compile(rf"^{re.escape(name)} = .*$", re.M)
                assert len(pattern.findall(variant)) == 1, f"the example has no single line '{name} = ...'"
                variant = pattern.sub(lambda _: f"{name} = {value}", variant)
            found.append((variant, body.strip("\n").splitlines()))
            code[1] = True
    if code is not None and not code[1]:
        raise AssertionError(f"a python block has no output block after it:\n{code[0][:200]}")
    return found


def run_python(code, cwd):
    script = pathlib.Path(cwd) / "_doc_example.py"
    script.write_text(code)
    try:
        r = subprocess.run([sys.executable, str(script)], cwd=cwd, capture_output=True, text=True, timeout=900)
    finally:
        script.unlink()
    assert r.returncode == 0, f"the example failed:\n{r.stdout}\n{r.stderr}"
    return [line.rstrip() for line in r.stdout.splitlines() if not FMPY_NOTE.match(line)]


MD_EXAMPLES = [(p.name, k, ex) for p in markdown_files() for k, ex in enumerate(examples(blocks(p.read_text())))]


def test_the_documentation_has_examples_to_run():
    # The README's quick start has three: the default, a changed load, a clamped tilt.
    assert sum(1 for name, _, _ in MD_EXAMPLES if name == "README.md") >= 3
    for name in FMUS:
        assert examples(html_blocks(fmu_documentation(name))), name


@pytest.mark.parametrize("source,index,example", MD_EXAMPLES, ids=[f"{n}-{k}" for n, k, _ in MD_EXAMPLES])
def test_python_examples_print_what_the_text_says(source, index, example):
    code, expected = example
    assert run_python(code, ROOT) == [line.rstrip() for line in expected]


@pytest.mark.parametrize("name", FMUS)
def test_the_fmus_first_experiments_print_what_their_documentation_says(name, tmp_path):
    # As a user of the FMU alone: the archive in an empty folder, the example beside it.
    shutil.copy(dist_fmu(name), tmp_path / f"{name}.fmu")
    found = examples(html_blocks(fmu_documentation(name)))
    for code, expected in found:
        assert run_python(code, tmp_path) == [line.rstrip() for line in expected]
    assert (tmp_path / f"{name}-first-experiment.png").stat().st_size > 10_000, "the figure is written"


# Results tables: column header -> (the summary.json quantities its cell states, separated by
# " / ", and the scale to the printed unit). A quantity is a metric, an envelope figure, or
# (envelope figure, index) for the trolley / carriage pairs.
COLUMNS = {
    "y_L max (mm)": (["y_L_max_error"], 1e3),
    "y_L steady (mm)": (["y_L_steady_error"], 1e3),
    "φ_L max (°)": (["phi_L_max_error_deg"], 1.0),
    "φ_L steady (°)": (["phi_L_steady_error_deg"], 1.0),
    "τ_MT / τ_MC peak (N·m)": (["tau_MT_peak", "tau_MC_peak"], 1.0),
    "settling y / φ": (["y_L_settling", "phi_L_settling"], 1.0),
    "final y_L (mm)": (["final_y_L_error_mm"], 1.0),
    "final φ_L (°)": (["final_phi_L_error_deg"], 1.0),
    "saturated T / C (s)": (["saturation_T_longest", "saturation_C_longest"], 1.0),
    "contacts": (["end_stop_contacts"], 1.0),
    "noise T / C (N·m)": ([("torque_noise", 0), ("torque_noise", 1)], 1.0),
    "oscillation T / C (N·m)": ([("torque_oscillation", 0), ("torque_oscillation", 1)], 1.0),
    "final swing T / C (N·m)": ([("final_torque_swing", 0), ("final_torque_swing", 1)], 1.0),
    "verdict": (["verdict"], None),
}


def commands_and_tables(text):
    """[(command, [table rows as lists of cells, header first])] in the order of the text."""
    out = []
    fence = None  # the language of the open ``` block
    table = []
    for line in text.splitlines() + [""]:
        if line.startswith("```"):
            m = FENCE.match(line)
            fence = None if fence is not None else (m.group(1) if m else "")
            continue
        if fence is not None and fence != "sh":
            continue
        if fence == "sh":
            cmd = line.split(" #")[0].strip()
            if cmd.startswith(RUNNABLE):
                out.append((cmd, []))
            continue
        if line.startswith("|"):
            table.append([c.strip() for c in line.strip().strip("|").split("|")])
            continue
        if table:
            if table[0][0] == "run":
                assert out, f"a results table before any command: {table[0]}"
                out[-1][1].append([table[0]] + table[2:])
            table = []
    return out


def summaries(out_dir):
    data = json.loads((out_dir / "summary.json").read_text())
    runs = data["runs"] if isinstance(data, dict) else data
    by_label = {}
    for r in runs:
        label = r["scenario"] + (f"/{r['case']}" if r["case"] else "") + f" {r['variant']}"
        by_label.setdefault(label, []).append(r)
    return by_label


def metric(run, key):
    if key == "verdict":
        return run.get("verdict")
    name, index = key if isinstance(key, tuple) else (key, None)
    value = run["metrics"][name] if name in run["metrics"] else (run.get("envelope") or {}).get(name, "absent")
    assert value != "absent", f"summary.json has no {name}"
    return value if index is None else value[index]


def check_cell(label, header, cell, runs, keys, scale):
    parts = [p.strip() for p in cell.split(" / ")]
    assert len(parts) == len(keys), f"{label}: {header}: '{cell}' states {len(parts)} values, not {len(keys)}"
    for key, stated in zip(keys, parts):
        values = [metric(r, key) for r in runs]
        if scale is None:
            assert set(values) == {stated}, f"{label}: {header} says {stated}, measured {values}"
        elif stated in ("-", "–"):
            assert all(v is None for v in values), f"{label}: {header} says none, measured {values}"
        else:
            number = stated.replace("−", "-")
            assert re.fullmatch(r"-?\d+(\.\d+)?", number), f"{label}: {header}: '{stated}' is no number"
            decimals = len(number.split(".")[1]) if "." in number else 0
            measured = max(values) * scale
            assert math.isclose(measured, float(number), abs_tol=0.5 * 10**-decimals + 1e-12), \
                f"{label}: {header} says {stated}, measured {measured:.{decimals + 2}f}"


COMMANDS = [(p.name, cmd, tables) for p in markdown_files() for cmd, tables in commands_and_tables(p.read_text())]


def test_every_command_line_is_in_a_sh_block():
    # A command written elsewhere (indented, in a table) would escape the run below.
    for p in markdown_files():
        outside, in_block = [], False
        for line in p.read_text().splitlines():
            if line.startswith("```"):
                in_block = not in_block
            elif not in_block and line.strip().startswith(RUNNABLE):
                outside.append(line)
        assert not outside, f"{p.name}: command lines outside a ```sh block: {outside}"
    assert any(cmd.startswith("./run.sh") for _, cmd, _ in COMMANDS)


@pytest.mark.parametrize("source,command,tables", COMMANDS, ids=[f"{s}: {c}" for s, c, _ in COMMANDS])
def test_commands_run_and_their_tables_state_what_they_measured(source, command, tables):
    argv = shlex.split(command)
    r = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, f"{command}:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    if not tables:
        return
    out = ROOT / (argv[argv.index("--out") + 1] if "--out" in argv else "out")
    measured = summaries(out)
    columns = COLUMNS
    for table in tables:
        header, rows = table[0], table[1:]
        for h in header[1:]:
            assert h in columns, f"{source}: column '{h}' is not one the test can check"
        for row in rows:
            m = re.match(r"`([^`]+)`", row[0])
            if not m:
                continue  # the paper's measured values, not a run
            label = m.group(1)
            assert label in measured, f"{source}: {command} ran no '{label}' (ran {sorted(measured)})"
            for h, cell in zip(header[1:], row[1:]):
                check_cell(label, h, cell, measured[label], *columns[h])


def fmus_sections():
    """{fmu: (its part of docs/fmus.md, [(names, default cell) of every parameter row])}."""
    sections, fmu = {}, None
    for line in (ROOT / "docs" / "fmus.md").read_text().splitlines():
        if line.startswith("## "):
            fmu = {"## CranePlant": "CranePlant", "## CraneController": "CraneController"}.get(line.strip())
            if fmu:
                sections[fmu] = ([], [])
        if not fmu:
            continue
        sections[fmu][0].append(line)
        m = re.match(r"^\| ((?:`[^`]+`(?:, )?)+) \| ([^|]+) \|[^|]*\|[^|]+\|$", line)
        if m:
            sections[fmu][1].append((re.findall(r"`([^`]+)`", m.group(1)), m.group(2).strip()))
    return {k: ("\n".join(text), rows) for k, (text, rows) in sections.items()}


@pytest.mark.parametrize("fmu", FMUS)
def test_the_reference_names_every_parameter_with_its_default(fmu):
    text, rows = fmus_sections()[fmu]
    md = fmpy.read_model_description(dist_fmu(fmu))
    var = {v.name: v for v in md.modelVariables}
    parameters = {n for n, v in var.items() if v.causality == "parameter"}
    named = set(re.findall(r"`([^`]+)`", text))
    assert parameters <= named, f"docs/fmus.md leaves out {sorted(parameters - named)}"
    checked = set()
    for names, cell in rows:
        parts = [p.strip() for p in cell.split(",")]
        if len(parts) == 1:
            parts *= len(names)
        assert len(parts) == len(names), (names, cell)
        for name, stated in zip(names, parts):
            v = var.get(name)
            assert v is not None and v.causality == "parameter", f"{fmu} has no parameter {name}"
            stated = stated.split()[0]
            if v.type == "Boolean":
                assert stated == v.start, f"{fmu}.{name}: docs {stated}, start {v.start}"
            else:
                assert math.isclose(float(stated), float(v.start), rel_tol=1e-12), \
                    f"{fmu}.{name}: docs {stated}, start {v.start}"
            checked.add(name)
    # The parameters without a row of their own are the controller's copy of the plant's
    # model, which the text says has the plant's defaults: check them against the plant's.
    if fmu == "CraneController":
        plant = {v.name: v for v in fmpy.read_model_description(dist_fmu("CranePlant")).modelVariables}
        for name in sorted(parameters - checked):
            assert name in plant and plant[name].start == var[name].start, f"{name} has no row and is no copy of the plant's"
    else:
        assert checked == parameters, f"no default row for {sorted(parameters - checked)}"
