"""The package's cached FMU (phaseplane.fmi.default_fmu): where it is kept, verified before each use,
rebuilt when damaged; and the FMU a function is given (resolve_fmu).

Each test has a cache folder of its own ($PHASEPLANE_CACHE).
"""

import dataclasses
import hashlib
import os
import shutil
import subprocess
import sys
import zipfile

import pytest

from phaseplane.fmi import build as build_module
from phaseplane.fmi import default_fmu as cache
from phaseplane.fmi.driver import FmuRunner

LINUX_BINARY = build_module.LINUX_BINARY


@pytest.fixture
def cached(tmp_path, monkeypatch):
    """The cached FMU, built once into this test's cache folder."""
    monkeypatch.setenv("PHASEPLANE_CACHE", str(tmp_path / "cache"))
    return cache.default_fmu()


def _runs(fmu):
    with FmuRunner(fmu) as runner:
        return float(runner.run({}, 0.1, 1e-2)["alpha"][-1])


def test_the_sha256_is_kept_beside_the_fmu_and_a_sound_one_is_reused(cached):
    checksum = cached.with_name("SteeringPendulum.fmu.sha256").read_text().split()[0]
    assert checksum == hashlib.sha256(cached.read_bytes()).hexdigest()
    built_at = cached.stat().st_mtime_ns
    assert cache.default_fmu() == cached and cached.stat().st_mtime_ns == built_at


def _garble_binary(fmu):
    with zipfile.ZipFile(fmu) as z:
        entries = {info: z.read(info) for info in z.infolist()}
    with zipfile.ZipFile(fmu, "w") as z:
        for info, data in entries.items():
            z.writestr(info, b"\0" * len(data) if info.filename == LINUX_BINARY else data)


DAMAGES = {
    "truncated": lambda fmu: fmu.write_bytes(fmu.read_bytes()[: fmu.stat().st_size // 2]),
    "zero bytes": lambda fmu: fmu.write_bytes(b""),
    "a damaged binary": _garble_binary,
    "no checksum": lambda fmu: fmu.with_name(fmu.name + ".sha256").unlink(),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_fmu_is_rebuilt_with_a_warning(cached, damage):
    sound = cached.read_bytes()
    expected = 0.0  # alpha(0.1 s) of Table 1's forced pendulum: held by static friction until t = asin(0.2) = 0.2 s
    DAMAGES[damage](cached)
    with pytest.warns(UserWarning, match=f"the cached FMU {cached} is damaged .*: rebuilding it"):
        assert cache.default_fmu() == cached
    assert cached.read_bytes() == sound
    assert _runs(cached) == expected


def test_the_key_covers_the_bridge_sources_and_its_flags(tmp_path, monkeypatch):
    key = cache._build_key()
    edited = tmp_path / "fmi2_bridge.c"
    edited.write_bytes(build_module.BRIDGE_SOURCE.read_bytes() + b"\n/* edited */\n")
    monkeypatch.setattr(build_module, "FMI2_BRIDGE", dataclasses.replace(build_module.FMI2_BRIDGE, source=edited))
    assert cache._build_key() != key
    monkeypatch.undo()
    shared = tmp_path / "fmi_python.c"
    shared.write_bytes(build_module.SHARED_SOURCES[0].read_bytes() + b"\n/* edited */\n")
    monkeypatch.setattr(build_module, "SHARED_SOURCES", (shared, *build_module.SHARED_SOURCES[1:]))
    assert cache._build_key() != key
    monkeypatch.undo()
    monkeypatch.setattr(build_module, "BRIDGE_FLAGS", (*build_module.BRIDGE_FLAGS, "-DEXTRA"))
    assert cache._build_key() != key


def test_the_leftovers_of_killed_builds_are_removed(tmp_path, monkeypatch):
    monkeypatch.setenv("PHASEPLANE_CACHE", str(tmp_path / "cache"))
    gone = subprocess.Popen([sys.executable, "-c", ""])
    gone.wait()
    killed = tmp_path / "cache" / "0123456789abcdef" / f".build-{gone.pid}-x1"
    running = tmp_path / "cache" / "0123456789abcdef" / f".build-{os.getpid()}-x2"
    for folder in (killed, running):
        folder.mkdir(parents=True)
        (folder / "SteeringPendulum.fmu").write_bytes(b"half a build")
    cache.default_fmu()
    assert not killed.exists() and running.exists()
    shutil.rmtree(running)


def test_the_cache_folder_is_phaseplane_cache_else_under_xdg_cache_home_else_home(tmp_path, monkeypatch):
    monkeypatch.setenv("PHASEPLANE_CACHE", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "mine"
    monkeypatch.setenv("PHASEPLANE_CACHE", "")  # empty: not set
    assert cache.cache_dir() == tmp_path / "xdg" / "phaseplane"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "phaseplane"


def test_a_given_fmu_is_used_as_it_is_and_a_missing_one_refused_with_how_to_build_one(tmp_path, monkeypatch):
    monkeypatch.setenv("PHASEPLANE_CACHE", str(tmp_path / "cache"))
    given = tmp_path / "Mine.fmu"
    given.write_bytes(b"not read here")
    assert cache.resolve_fmu(given) == given and cache.resolve_fmu(str(given)) == given
    with pytest.raises(ValueError, match=r"FMU not found: .*Absent\.fmu \(build one with: phaseplane build-fmu"):
        cache.resolve_fmu(tmp_path / "Absent.fmu")
    with pytest.raises(ValueError, match="FMU not found"):
        cache.resolve_fmu(tmp_path)  # a folder is not an FMU
    assert not (tmp_path / "cache").exists()  # nothing built for a given FMU
