"""The controller's layout as the README describes it: no file over 800 lines, and its stages
layered without circles: model < config < estimation < design < tick <
interfaces, each module using only the crate root and the layers below it (its tests may
reach further: they configure through the interfaces)."""
import re

from conftest import ROOT

LAYERS = ["model", "config", "estimation", "design", "tick", "interfaces"]
CONTROLLER = ROOT / "controller" / "src"


def test_no_controller_file_is_over_800_lines():
    files = list((ROOT / "controller").rglob("*.rs"))
    long = {str(p.relative_to(ROOT)): n for p in files if (n := len(p.read_text().splitlines())) > 800}
    assert files and not long, long


def layer_of(path):
    rel = path.relative_to(CONTROLLER)
    top = rel.parts[0].removesuffix(".rs")
    return top if top in LAYERS else None


def code_without_tests(text):
    """The file's text before its test module (`#[cfg(test)] mod ...`), comments removed."""
    m = re.search(r"#\[cfg\(test\)\]\s*mod\s+\w+", text)
    text = text[: m.start()] if m else text
    return re.sub(r"//[^\n]*", "", text)


def used_layers(code):
    """The top-level modules named by crate:: paths, also inside `use crate::{a::.., b::..}`."""
    used = set(re.findall(r"\bcrate::(\w+)", code))
    for group in re.findall(r"\buse\s+crate::\{([^;]*)\};", code, re.S):
        depth, start, parts = 0, 0, []
        for i, c in enumerate(group):
            depth += c == "{"
            depth -= c == "}"
            if c == "," and depth == 0:
                parts.append(group[start:i])
                start = i + 1
        parts.append(group[start:])
        used |= {p.strip().split("::")[0] for p in parts if p.strip()}
    return used & set(LAYERS)


def test_the_controller_stages_use_only_the_layers_below_them():
    files = [p for p in CONTROLLER.rglob("*.rs") if layer_of(p) and p.name != "tests.rs"]
    assert len(files) > 30, "the controller's stage folders are where the docs say"
    wrong = {}
    for p in files:
        layer = LAYERS.index(layer_of(p))
        above = sorted(u for u in used_layers(code_without_tests(p.read_text())) if LAYERS.index(u) > layer)
        if above:
            wrong[str(p.relative_to(ROOT))] = above
    assert not wrong, f"modules using a layer above their own: {wrong}"


def test_the_layer_check_sees_a_use_of_a_higher_layer():
    assert used_layers("use crate::{model::OperatingPoint, tick::law::Controller};") == {"model", "tick"}
    assert used_layers("let x = crate::interfaces::variables::T_S;") == {"interfaces"}
    assert used_layers(code_without_tests("// crate::tick in a comment\n")) == set()
    assert used_layers(code_without_tests("use crate::model::X;\n#[cfg(test)]\nmod tests { use crate::tick::Y; }")) == {"model"}
