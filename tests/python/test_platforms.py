"""Binaries for older Linux (glibc 2.17, as package.sh builds them with cargo-zigbuild) and
FMUs that carry binaries for several platforms."""
import os
import re
import subprocess
import sys
import zipfile

import fmpy
import pytest

from conftest import ROOT, dist_fmu

OLDEST = (2, 17)
MODELS = {"CranePlant": "package-plant", "CraneController": "package-controller"}


def glibc_versions(path):
    """The GLIBC_x.y versions a shared object's dynamic symbols require (objdump -T)."""
    out = subprocess.run(["objdump", "-T", str(path)], check=True, capture_output=True, text=True).stdout
    return {tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_(\d+(?:\.\d+)+)", out)}


def fmu_binaries(tmp_path):
    found = []
    for model in MODELS:
        with zipfile.ZipFile(dist_fmu(model)) as z:
            found.append(z.extract(f"binaries/linux64/{model}.so", tmp_path / model))
    return found


def shared_objects(tmp_path):
    return fmu_binaries(tmp_path) + [ROOT / "dist" / "lib" / "libcrane_controller.so"]


def test_the_version_check_can_fail():
    # The host's C library itself defines versions far above 2.17.
    libc = next(p for p in ["/lib/x86_64-linux-gnu/libc.so.6", "/usr/lib64/libc.so.6", "/lib64/libc.so.6"] if os.path.exists(p))
    assert max(glibc_versions(libc)) > OLDEST


def test_shared_binaries_need_at_most_glibc_2_17(tmp_path):
    for so in shared_objects(tmp_path):
        versions = glibc_versions(so)
        assert versions, f"{so}: no GLIBC version found: not a glibc binary?"
        newest = max(versions)
        print(f"{os.path.basename(so)}: newest GLIBC_{'.'.join(map(str, newest))}")
        assert newest <= OLDEST, f"{so} needs GLIBC_{'.'.join(map(str, newest))}"


@pytest.mark.parametrize("archive", ["libcrane_controller.a", "libcrane_bundle.a"])
def test_static_libraries_link_against_glibc_2_17(tmp_path, archive):
    """A static archive has no version requirements of its own: linking all of it into a
    shared object against zig's glibc 2.17 stubs fails on any newer symbol, and the result
    carries the versions it binds."""
    out = tmp_path / "whole.so"
    cmd = [sys.executable, "-m", "ziglang", "cc", "-target", "x86_64-linux-gnu.2.17", "-shared", "-o", str(out),
           "-Wl,--whole-archive", str(ROOT / "dist" / "lib" / archive), "-Wl,--no-whole-archive",
           "-lunwind", "-lpthread", "-ldl", "-lm", "-lc"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    newest = max(glibc_versions(out))
    print(f"{archive} linked for glibc 2.17: newest GLIBC_{'.'.join(map(str, newest))}")
    assert newest <= OLDEST


@pytest.mark.parametrize("model", MODELS)
def test_packaging_takes_one_binary_per_platform(tmp_path, model):
    with zipfile.ZipFile(dist_fmu(model)) as z:
        linux = z.extract(f"binaries/linux64/{model}.so", tmp_path)
        description = z.read("modelDescription.xml")
    fake = tmp_path / f"{model}.dll"
    fake.write_bytes(b"MZ not a real Windows library, only bytes to carry")
    out = tmp_path / f"{model}.fmu"
    packager = str(ROOT / "target" / "release" / MODELS[model])
    # The platforms in any order on the command line; the archive's order is fixed.
    subprocess.run([packager, "--binary", f"win64={fake}", "--binary", f"linux64={linux}", str(out)], check=True)
    with zipfile.ZipFile(out) as z:
        assert z.namelist() == ["modelDescription.xml", f"binaries/linux64/{model}.so", f"binaries/win64/{model}.dll",
                                "documentation/index.html"]
        assert z.read(f"binaries/win64/{model}.dll") == fake.read_bytes()
        assert z.read(f"binaries/linux64/{model}.so") == open(linux, "rb").read()
        assert z.read("modelDescription.xml") == description
    # The Linux binary of the multi-platform FMU still runs.
    md = fmpy.read_model_description(str(out))
    assert md.coSimulation.modelIdentifier == model
    result = fmpy.simulate_fmu(str(out), stop_time=0.01, step_size=1e-3, output=[md.modelVariables[0].name])
    assert len(result) >= 10
    # Refused: an unknown platform, a platform twice, nothing to package.
    for args in (["--binary", f"amiga={linux}"], ["--binary", f"linux64={linux}", "--binary", f"linux64={linux}"], []):
        r = subprocess.run([packager, *args, str(tmp_path / "bad.fmu")], capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.startswith(MODELS[model]), r.stderr
        assert not (tmp_path / "bad.fmu").exists()


def test_missing_binary_is_a_clear_error(tmp_path):
    r = subprocess.run([str(ROOT / "target" / "release" / "package-plant"), "--binary", f"win64={tmp_path / 'none.dll'}",
                        str(tmp_path / "x.fmu")], capture_output=True, text=True)
    assert r.returncode == 1 and "cannot read the win64 library" in r.stderr, r.stderr


def printed_target(line):
    """The glibc version at the start of scripts/linux-target.sh's line ("glibc 2.17 (...)")."""
    m = re.match(r"glibc (\d+(?:\.\d+)+)[ ,]", line)
    assert m, line
    return tuple(int(p) for p in m.group(1).split("."))


def test_the_fmus_binaries_are_for_the_glibc_package_sh_printed(tmp_path):
    """package.sh prints the glibc it targets and records the line in target/ with the FMUs
    (both modes build them): each FMU's binary needs at most that version."""
    recorded = ROOT / "target" / "package-linux-target"
    assert recorded.exists(), "run ./package.sh first"
    target = printed_target(recorded.read_text())
    for so in fmu_binaries(tmp_path):
        newest = max(glibc_versions(so))
        assert newest <= target, f"{so} needs GLIBC_{'.'.join(map(str, newest))}, package.sh printed {target}"


def stub(path, script):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\n" + script)
    path.chmod(0o755)


@pytest.fixture
def bare_root(tmp_path):
    """scripts/linux-target.sh in a tree of its own (no .venv), cargo itself (the toolchain's,
    not rustup's proxy beside the installed cargo-zigbuild) on an otherwise system-only PATH,
    and an empty CARGO_HOME."""
    root = tmp_path / "root"
    (root / "scripts").mkdir(parents=True)
    (root / "scripts" / "linux-target.sh").write_text((ROOT / "scripts" / "linux-target.sh").read_text())
    cargo = subprocess.run(["rustup", "which", "cargo"], check=True, capture_output=True, text=True).stdout.strip()
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "cargo").symlink_to(cargo)
    home = tmp_path / "cargo-home"
    (home / "bin").mkdir(parents=True)
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "CARGO_HOME": str(home), "HOME": os.environ.get("HOME", "/root")}

    def target(**extra):
        r = subprocess.run(["bash", str(root / "scripts" / "linux-target.sh")], env={**env, **extra},
                           capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        return r.stdout.strip()

    return root, bin_dir, home, target


def host_glibc():
    return os.confstr("CS_GNU_LIBC_VERSION").split()[1]


def test_without_cargo_zigbuild_the_binaries_are_for_the_hosts_glibc(bare_root):
    root, _, _, target = bare_root
    stub(root / ".venv" / "bin" / "python3", 'echo 0.13.0\n')
    line = target()
    assert line.startswith(f"glibc {host_glibc()}, this host's (cargo-zigbuild not found"), line
    assert printed_target(line) > OLDEST


def test_cargo_zigbuild_in_cargo_home_off_path_is_found(bare_root):
    """cargo finds cargo-zigbuild in $CARGO_HOME/bin when PATH does not have it."""
    root, _, home, target = bare_root
    stub(home / "bin" / "cargo-zigbuild", "exit 0\n")
    line = target()
    assert line.startswith(f"glibc {host_glibc()}, this host's (cargo-zigbuild found, zig not"), line
    stub(root / ".venv" / "bin" / "python3", '[ "$*" = "-m ziglang version" ] && echo 0.13.0\n')
    assert target() == "glibc 2.17 (cargo-zigbuild, zig 0.13.0 from python3 -m ziglang)"


@pytest.mark.parametrize("where", ["python3 on PATH", "zig on PATH", "CARGO_ZIGBUILD_ZIG_PATH", "CARGO_ZIGBUILD_PYTHON_PATH"])
def test_zig_outside_the_venv_is_found(bare_root, tmp_path, where):
    """Wherever cargo-zigbuild looks for zig: `python3 -m ziglang`, `zig`, or the paths its
    two variables name."""
    _, bin_dir, home, target = bare_root
    stub(home / "bin" / "cargo-zigbuild", "exit 0\n")
    python = '[ "$*" = "-m ziglang version" ] && echo 0.13.0\n'
    zig = '[ "$*" = "version" ] && echo 0.13.0\n'
    extra = {}
    if where == "python3 on PATH":
        stub(bin_dir / "python3", python)
    elif where == "zig on PATH":
        stub(bin_dir / "zig", zig)
    elif where == "CARGO_ZIGBUILD_ZIG_PATH":
        stub(tmp_path / "elsewhere" / "my-zig", zig)
        extra["CARGO_ZIGBUILD_ZIG_PATH"] = str(tmp_path / "elsewhere" / "my-zig")
    else:
        stub(tmp_path / "elsewhere" / "py", python)
        extra["CARGO_ZIGBUILD_PYTHON_PATH"] = str(tmp_path / "elsewhere" / "py")
    line = target(**extra)
    assert line.startswith("glibc 2.17 (cargo-zigbuild, zig 0.13.0 from "), line
