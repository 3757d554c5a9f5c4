"""The shipped checkpoints load and reach their stated mIoU on a small fixed eval set."""

from __future__ import annotations

import json

import pytest
import torch

from perception.models import ASSET_DIR, PROTOCOLS, load_checkpoint

MANIFEST = json.loads((ASSET_DIR / "manifest.json").read_text())
FIXTURE = MANIFEST["fixture"]
# Every set in assets/models states its figures on a fixture of its own style: the shipped one and
# the classic set it replaced (round 27), whose checkpoints experiments still name.
SETS = {"shipped": ASSET_DIR, "classic": ASSET_DIR / "classic"}


def _fixture(folder):
    return json.loads((folder / "manifest.json").read_text())["fixture"]


@pytest.fixture(scope="module")
def fixture_sets(tmp_path_factory):
    """One generated fixture per set, made on first use."""
    from envs.datagen import generate_dataset

    made = {}

    def get(set_name):
        if set_name not in made:
            fixture = _fixture(SETS[set_name])
            out = tmp_path_factory.mktemp(f"fixture_{set_name}")
            style = fixture.get("style", "classic")  # the style the stated figures were measured in
            generate_dataset(
                out, fixture["seeds"], fixture["frames_per_scene"], "fixture", progress=False, style=style
            )
            made[set_name] = out
        return made[set_name]

    return get


@pytest.mark.parametrize("name", sorted(MANIFEST["models"]))
def test_checkpoint_loads_with_weights_only(name):
    record = MANIFEST["models"][name]
    path = ASSET_DIR / record["file"]
    raw = torch.load(path, map_location="cpu", weights_only=True)
    assert raw["model"]["name"] == name and "optimizer" not in raw
    model, meta = load_checkpoint(path)
    assert meta["data"]["train_seeds"] and not (set(meta["data"]["train_seeds"]) & set(FIXTURE["seeds"]))


def test_shipped_checkpoints_fit_the_budget():
    total = sum((ASSET_DIR / r["file"]).stat().st_size for r in MANIFEST["models"].values())
    assert total <= 30 * 2**20


@pytest.mark.parametrize(
    "set_name,name", [(s, n) for s, folder in SETS.items() for n in sorted(_fixture(folder)["miou"])]
)
def test_stated_miou_on_the_fixture(set_name, name, fixture_sets):
    from perception.evaluate import evaluate

    assert name in PROTOCOLS
    stated = _fixture(SETS[set_name])["miou"][name]
    result = evaluate(name, fixture_sets(set_name), models_dir=SETS[set_name])
    assert result["miou"] >= stated - 0.01, result["miou"]


def test_each_fixture_is_in_its_sets_style():
    """A fixture measured in another style than its set's training data would state figures on
    out-of-distribution scenes: the shipped fixture is home, the classic one classic."""
    assert _fixture(ASSET_DIR)["style"] == "home"
    assert _fixture(ASSET_DIR / "classic")["style"] == "classic"


def test_the_classic_set_is_whole_and_every_checkpoint_fits_the_budget():
    """The set shipped until round 27 (assets/models/classic) keeps its own checkpoints, trained
    on classic scenes, its refinements and bars; both sets and the attackers stay under 30 MB."""
    from perception.train3d import load_refiner

    classic = ASSET_DIR / "classic"
    records = json.loads((classic / "manifest.json").read_text())["models"]
    assert set(records) == set(MANIFEST["models"])
    for name, record in records.items():
        _, meta = load_checkpoint(classic / record["file"])
        assert meta["data"].get("style", "classic") == "classic", name
        shipped = load_checkpoint(ASSET_DIR / MANIFEST["models"][name]["file"])[1]
        assert shipped["data"]["style"] == "home", name
    for name in ("refine3d", "refine3d_nolift"):
        load_refiner(classic / f"{name}.pt")
    assert (classic / "min_confidence.json").is_file()
    total = sum(p.stat().st_size for p in ASSET_DIR.rglob("*.pt"))
    assert total <= 30 * 2**20, total
