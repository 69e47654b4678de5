"""Model files: round trip, refusal of truncated / tampered / unstable files, LASA YAML export."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from lfd_ds.ds import SEDS, export_lasa_yaml, load_model, save_model
from lfd_ds.ds.gmm_ds import GMMDS
from lfd_ds.ds.model_io import FORMAT_VERSION, content_hash
from lfd_ds.errors import DataError, ModelFileError, StabilityError
from lfd_ds.testing import ATTRACTOR_2D, demos_2d, demos_3d


@pytest.fixture(scope="module")
def model_2d():
    return SEDS().fit_demos(demos_2d(n=4))


@pytest.fixture(scope="module")
def model_3d():
    return SEDS().fit_demos(demos_3d(n=8))


def _rewrite(path, content, fix_hash: bool):
    if fix_hash:
        content["sha256"] = content_hash(content)
    path.write_text(json.dumps(content, indent=1))


def test_round_trip_is_exact(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    loaded = load_model(path)
    for name in ("A_", "b_", "P_", "attractor_", "priors_", "means_", "covariances_"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(model_2d, name))
    X = np.random.default_rng(0).normal(size=(100, 2))
    np.testing.assert_array_equal(loaded(X), model_2d(X))
    assert loaded.get_params() == model_2d.get_params()
    assert loaded.fit_info_["n_components"] == model_2d.n_components_
    assert loaded.training_["task"] == "spiral" and loaded.stability_report_.certified
    Z = np.random.default_rng(1).normal(size=(20, 4))
    np.testing.assert_allclose(loaded.gmm_.predict_proba(Z), model_2d.gmm_.predict_proba(Z), rtol=1e-10)


def test_file_is_documented_human_readable_json(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    text = path.read_text()
    content = json.loads(text)
    assert content["format"] == "lfd_ds.model" and content["version"] == FORMAT_VERSION
    assert content["dim"] == 2 and content["n_components"] == model_2d.n_components_
    assert set(content["ds"]) == {"attractor", "priors", "means", "covariances", "A", "b", "P", "max_speed"}
    assert content["sha256"] == content_hash(content)
    assert content["certificate"]["certified"] is True
    assert "\n" in text and max(len(line) for line in text.splitlines()) < 2000   # one row per line


def test_truncated_file_is_refused(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ModelFileError, match="not valid JSON, truncated or corrupted"):
        load_model(path)


def test_edited_number_is_refused_by_the_hash(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    content = json.loads(path.read_text())
    content["ds"]["A"][0][0][0] *= 1.01
    _rewrite(path, content, fix_hash=False)
    with pytest.raises(ModelFileError, match="hash mismatch"):
        load_model(path)


def test_unstable_edit_with_a_fixed_up_hash_is_refused_by_the_certificate(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    content = json.loads(path.read_text())
    content["ds"]["A"][0] = [[1.0, 0.0], [0.0, 1.0]]      # an unstable component
    content["ds"]["b"][0] = (-np.eye(2) @ ATTRACTOR_2D).tolist()
    _rewrite(path, content, fix_hash=True)
    with pytest.raises(ModelFileError, match="fails its stability certificate"):
        load_model(path)
    model = load_model(path, check=False)                  # lfd-ds check's way in
    assert not model.ds_.A[0].tolist() == model_2d.A_[0].tolist()


def test_harmless_edit_with_a_fixed_up_hash_loads(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    content = json.loads(path.read_text())
    content["training"]["source"] = "renamed"
    _rewrite(path, content, fix_hash=True)
    assert load_model(path).training_["source"] == "renamed"


@pytest.mark.parametrize("edit, match", [
    (lambda c: c.update(format="something"), "expected format"),
    (lambda c: c.update(version=99), "expected version 1, found 99"),
    (lambda c: c.pop("sha256"), "expected a field 'sha256'"),
    (lambda c: c["ds"].pop("P"), "ds is missing"),
    (lambda c: c["ds"].update(A=[[1.0]]), "malformed model"),
    (lambda c: c["ds"].update(covariances=[[[1.0, 2.0], [2.0, 1.0]]] * len(c["ds"]["priors"])),
     "positive-definite"),
    (lambda c: c.update(dim=3), "do not match"),
])
def test_malformed_files_are_refused(model_2d, tmp_path, edit, match):
    path = model_2d.save(tmp_path / "m.json")
    content = json.loads(path.read_text())
    edit(content)
    _rewrite(path, content, fix_hash="sha256" in content)
    with pytest.raises(ModelFileError, match=match):
        load_model(path)


def test_missing_and_non_object_files(tmp_path):
    with pytest.raises(ModelFileError, match="not found"):
        load_model(tmp_path / "nope.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ModelFileError, match="expected a JSON object"):
        load_model(tmp_path / "list.json")


def test_an_uncertified_model_is_never_saved(model_2d, tmp_path):
    path = model_2d.save(tmp_path / "m.json")
    before = path.read_bytes()
    bad = SEDS()
    bad.__dict__.update(model_2d.__dict__)
    ds = model_2d.ds_
    A = ds.A.copy()
    A[0] = np.eye(2)
    bad.ds_ = GMMDS(ds.priors, ds.means, ds.covariances, A, attractor=ds.attractor, P=ds.P)
    with pytest.raises(StabilityError, match="refusing to save"):
        bad.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]   # no temporary left behind


# -- LASA YAML ------------------------------------------------------------------------------------


def _parse_yaml(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        key, _, value = line.partition(":")
        value = value.strip()
        if value.startswith("["):
            out[key] = np.array([float(v) for v in value.strip("[]").split(",")])
        elif value.startswith('"'):
            out[key] = json.loads(value)
        else:
            out[key] = int(value) if value.isdigit() else float(value)
    return out


def _lpv_eval(y: dict, X: np.ndarray) -> np.ndarray:
    """LASA's LPV-DS evaluation from the YAML alone (column-major reshapes)."""
    K, M = y["K"], y["M"]
    mu = y["Mu"].reshape((M, K), order="F")
    sigma = y["Sigma"].reshape((M, M, K), order="F")
    A = y["A"].reshape((M, M, K), order="F")
    att = y["attractor"]
    dens = np.stack([y["Priors"][k] * multivariate_normal(mu[:, k], sigma[:, :, k]).pdf(X)
                     for k in range(K)], axis=1)
    gamma = dens / dens.sum(axis=1, keepdims=True)
    return np.einsum("nk,ijk,nj->ni", gamma, A, X - att)


@pytest.mark.parametrize("which", ["model_2d", "model_3d"])
def test_lasa_yaml_evaluates_to_the_same_velocities(which, request, tmp_path):
    model = request.getfixturevalue(which)
    path = export_lasa_yaml(model, tmp_path / "ds.yml")
    y = _parse_yaml(path.read_text())
    d = model.dim
    assert y["K"] == model.n_components_ and y["M"] == d and y["name"] == model.training_["task"]
    assert len(y["Sigma"]) == d * d * y["K"] and len(y["x0_all"]) % d == 0
    assert not np.allclose(model.A_, np.swapaxes(model.A_, 1, 2))  # so a transposition would show
    rng = np.random.default_rng(2)
    X = model.means_[rng.integers(model.n_components_, size=200)] + 0.05 * rng.normal(size=(200, d))
    np.testing.assert_allclose(_lpv_eval(y, X), model(X), rtol=1e-9, atol=1e-12)
    if which == "model_3d":
        assert y["dt"] == pytest.approx(1 / 125)


def test_yaml_numbers_are_yaml_floats(model_2d, tmp_path):
    text = export_lasa_yaml(model_2d, tmp_path / "ds.yml").read_text()
    for line in text.splitlines():
        if line.startswith(("Priors", "Mu", "Sigma", "A:", "attractor")):
            for v in line.split(":", 1)[1].strip(" []").split(","):
                assert "." in v.strip().split("e")[0], v   # YAML 1.1 reads 1e-05 as a string


def test_save_reuses_a_current_certificate_and_rechecks_a_changed_model(model_2d, tmp_path, monkeypatch):
    from lfd_ds.ds import certificate

    calls = []
    real = certificate.check_stability
    monkeypatch.setattr(certificate, "check_stability", lambda *a, **k: calls.append(1) or real(*a, **k))
    model = load_model(model_2d.save(tmp_path / "a.json"))   # load certifies (one call)
    n = len(calls)
    model.save(tmp_path / "b.json")                          # its report is current: reused
    assert len(calls) == n
    ds = model.ds_                                           # a changed field: checked again
    model.ds_ = GMMDS(ds.priors, ds.means, ds.covariances, 1.01 * ds.A, attractor=ds.attractor, P=ds.P)
    model.save(tmp_path / "c.json")
    assert len(calls) == n + 1


# -- the model's state and the policy of lfd_ds.ds.files ----------------------------------------


def test_state_round_trip_without_a_file(model_2d):
    state = model_2d.to_state()
    assert json.loads(json.dumps(state)) == state                 # plain JSON types
    again = SEDS.from_state(state)
    assert again.to_state() == state and not hasattr(again, "stability_report_")
    X = np.random.default_rng(3).normal(size=(50, 2))
    np.testing.assert_array_equal(again(X), model_2d(X))


def test_from_state_names_the_bad_field(model_2d):
    with pytest.raises(DataError, match="expected a field 'ds'"):
        SEDS.from_state({})
    with pytest.raises(DataError, match="ds is missing"):
        SEDS.from_state({"ds": {}})
    state = model_2d.to_state()
    state["feature_mixture"] = {"weights": [1.0]}
    with pytest.raises(DataError, match="KeyError"):
        SEDS.from_state(state)
    with pytest.raises(DataError, match="to_state: expected a fitted model"):
        SEDS().to_state()


def test_save_model_dispatches_on_the_model_type(model_2d, tmp_path):
    path = save_model(model_2d, tmp_path / "m.json")
    np.testing.assert_array_equal(load_model(path).A_, model_2d.A_)
    with pytest.raises(DataError, match="expected a model of type SEDS, found GMMDS"):
        save_model(model_2d.ds_, tmp_path / "x.json")
    content = json.loads(path.read_text())
    content["model_type"] = "LPVDS"
    _rewrite(path, content, fix_hash=True)
    with pytest.raises(ModelFileError, match="expected model_type 'SEDS', found 'LPVDS'"):
        load_model(path)
