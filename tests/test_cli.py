"""The command line as a user runs it: real subprocesses, real files, one-line errors, exit 2."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from datagen.physics.environment import BASELINE

ROOT = Path(__file__).resolve().parent.parent


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "datagen", *map(str, args)], cwd=cwd, capture_output=True, text=True)


@pytest.fixture()
def env_file(tmp_path):
    def write(**changes):
        d = BASELINE.to_dict()
        for path, v in changes.items():
            *keys, last = path.split("__")
            node = d
            for k in keys:
                node = node[k]
            if v is None:
                del node[last]
            else:
                node[last] = v
        p = tmp_path / "env.yaml"
        p.write_text(yaml.safe_dump(d))
        return p
    return write


def test_modes_prints_the_count_and_wavenumbers(env_file):
    r = cli("modes", "--env", env_file(), "--freq", 150)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("9 trapped modes at 150 Hz")
    j = json.loads(cli("modes", "--env", env_file(), "--freq", 150, "--json").stdout)
    assert j["modes"] == 9 == len(j["k_real_per_m"])
    assert all(0.53 < k < 2 * np.pi * 150 / 1480 for k in j["k_real_per_m"])


def test_field_writes_complex64_on_the_default_grids(env_file, tmp_path):
    out = tmp_path / "sub" / "p.npy"
    r = cli("field", "--env", env_file(), "--out", out)
    assert r.returncode == 0, r.stderr
    p = np.load(out)
    assert p.dtype == np.complex64 and p.shape == (30, 191, 101)
    assert not list(out.parent.glob("*.tmp*"))
    r = cli("field", "--env", env_file(), "--out", out, "--freqs", "150:160:5", "--depths", "10:20:10", "--ranges-km", "5:6:0.5")
    assert np.load(out).shape == (2, 3, 3)


@pytest.mark.parametrize("change, args, field", [
    ({"sediment__thickness": None}, (), "sediment.thickness"),                 # a missing key
    ({"sediment__thickness": -3.0}, (), "sediment.thickness"),                 # negative thickness
    ({"receiver_height": -0.5}, (), "receiver_height"),                        # receiver below the bottom
    ({"water__ssp": [[0, 1480], [0, 1490]]}, (), "water.ssp[1].depth"),        # SSP not increasing
    ({"basement__colour": 3}, (), "basement.colour"),                          # unknown key
    ({}, ("--freq", 250), "--freq"),                                           # outside the band
])
def test_bad_input_gets_one_line_naming_the_field(env_file, change, args, field):
    r = cli("modes", "--env", env_file(**change), *(args or ("--freq", 150)))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}:"), r.stderr
    assert "allowed" in lines[0]


def test_source_deeper_than_the_water_is_refused_and_nothing_is_written(env_file, tmp_path):
    out = tmp_path / "p.npy"
    r = cli("field", "--env", env_file(), "--out", out, "--depths", "2:80:2")
    assert r.returncode == 2 and r.stderr.startswith("error: --depths[34]: got 70.0") and "in the water" in r.stderr
    assert not out.exists()


def test_an_existing_output_survives_a_refused_run(env_file, tmp_path):
    out = tmp_path / "p.npy"
    np.save(out, np.arange(3))
    r = cli("field", "--env", env_file(), "--out", out, "--freqs", "50:60:1")
    assert r.returncode == 2
    assert np.load(out).tolist() == [0, 1, 2]


def test_sensitivity_writes_csv_and_png(tmp_path):
    r = cli("sensitivity", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    rows = (tmp_path / "sensitivity.csv").read_text().splitlines()
    assert rows[0] == "parameter,unit,value,baseline,mse"
    by = {}
    for row in rows[1:]:
        name, _, v, b, e = row.split(",")
        by.setdefault(name, []).append((float(v), float(b), float(e)))
    assert len(by) == 10
    for name, vals in by.items():
        at_base = min(vals, key=lambda t: abs(t[0] - t[1]))
        assert at_base[2] < 1e-10, name  # Eq. 11 vanishes at the baseline
    # the paper's ranking: source and sediment parameters dominate the basement attenuation
    peak = {n: max(e for _, _, e in v) for n, v in by.items()}
    assert peak["sediment_speed_m_s"] > 10 * peak["basement_attenuation_db_wl"]
    assert (tmp_path / "sensitivity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "ETA" in r.stdout


@pytest.mark.parametrize("args, field", [
    (("--ranges-km", "0:20:0.1"), "--ranges-km[0]"),        # in the user's unit: km
    (("--ranges-km", "1:inf:1"), "--ranges-km"),
    (("--freqs", "100:nan:1"), "--freqs"),
])
def test_field_grid_errors_name_the_option_as_typed(env_file, tmp_path, args, field):
    r = cli("field", "--env", env_file(), "--out", tmp_path / "p.npy", *args)
    assert r.returncode == 2 and r.stderr.startswith(f"error: {field}:"), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_sensitivity_takes_no_bathymetry(tmp_path):
    """Eq. 11 perturbs a range-independent baseline: --bty was accepted there and, without --env, ignored."""
    (tmp_path / "track.bty").write_text("'L'\n2\n0 70\n20 72\n")
    r = cli("sensitivity", "--bty", tmp_path / "track.bty", "--out", tmp_path / "s")
    assert r.returncode == 2 and "unrecognized arguments: --bty" in r.stderr and not (tmp_path / "s").exists()


def test_sensitivity_checks_every_sweep_before_any_work(tmp_path):
    """The water-depth sweep goes down to 65 m: a 66 m source fails at once, nothing written."""
    out = tmp_path / "s"
    r = cli("sensitivity", "--source-depth", 66, "--out", out)
    assert r.returncode == 2 and r.stderr.startswith("error: --source-depth[0]: got 66.0")
    assert not out.exists() and "ETA" not in r.stdout


@pytest.mark.parametrize("cli_name, argv", [
    ("datagen", ["sensitivity", "--out", "{f}"]),
    ("datagen", ["generate", "--config", "tiny", "--out", "{f}/data"]),
    ("datagen", ["mismatch", "--config", "tiny", "--out", "{f}/suite", "--samples", "32"]),
    ("infer", ["localize", "--models", "{bundle}", "--input", "{spectra}", "--out", "{f}/r.json"]),
    ("infer", ["evaluate", "--models", "{bundle}", "--data", "{data}", "--out", "{f}"]),
    ("infer", ["trial", "--models", "{bundle}", "--out", "{f}", "--pulses", "2"]),
    ("train", ["fit", "--config", "tiny", "--model", "ResNet50-2-2-R", "--data", "{data}", "--out", "{f}"]),
    ("oceanloc", ["run", "--out", "{f}"]),
    ("oceanloc", ["sweep", "--sweep", "mini", "--data", "{data}", "--out", "{f}"]),
])
def test_an_out_that_is_a_file_is_refused_before_any_work(cli_name, argv, tiny_bundle, tiny_dataset, tmp_path, capsys):
    """mkdir raised FileExistsError or NotADirectoryError there, some commands after their work."""
    import importlib
    f = tmp_path / "taken.npy"
    np.save(f, np.ones((2, 101)))
    spectra = tmp_path / "x.npy"
    np.save(spectra, np.ones((2, 101)))
    before = f.read_bytes()
    main = importlib.import_module(f"{cli_name}.cli").main
    capsys.readouterr()
    code = main([a.format(f=f, bundle=tiny_bundle, data=tiny_dataset[0], spectra=spectra) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --out: ") and f"a directory ({f} is a file)" in err[0], err
    assert f.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["taken.npy", "x.npy"]
