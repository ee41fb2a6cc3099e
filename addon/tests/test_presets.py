"""Presets (core/presets/): the on-disk format, its validation, re-derivation from the database,
packs, the command line and the shipped library (presets/)."""

import hashlib
import json
import re
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from brdfmix.core import bridge, presets
from brdfmix.core.atlas import Atlas
from brdfmix.core.database import open_database
from brdfmix.core.errors import FormatError, InvalidArgument
from brdfmix.core.native import native

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "presets"

RECIPES = {
    "format": "brdfmix-recipes",
    "version": 1,
    "atlas": {"method": "mds", "auto": True},
    "presets": [
        {
            "name": "Satin Gold",
            "material": "gold-satin",
            "category": "metals",
            "tags": ["Gold", "metal"],
            "description": "Gold, satin.",
        },
        {
            "name": "Gold Velvet",
            "a": "gold-polished",
            "b": "red-fabric-velvet",
            "t": 0.4,
            "category": "blends",
            "tags": "gold, velvet",
            "description": "Between gold and velvet.",
        },
        {
            "name": "Rubber to Plastic",
            "a": "black-rubber",
            "b": "black-plastic-glossy",
            "steps": 3,
            "category": "transitions",
            "tags": ["transition"],
            "description": "Rubber to plastic.",
        },
    ],
}


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def snapshot(folder):
    """{relative path: bytes} of every file under folder (to prove nothing changed)."""
    folder = Path(folder)
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def run(*args):
    return subprocess.run([sys.executable, "-m", "brdfmix", *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def db():
    return open_database("builtin")


@pytest.fixture(scope="module")
def library(db, tmp_path_factory):
    out = tmp_path_factory.mktemp("library")
    built = presets.build_library(db, RECIPES, out)
    return out, built


@pytest.fixture()
def copy_of(library, tmp_path):
    def make(slug):
        dst = tmp_path / "lib" / slug
        shutil.copytree(library[0] / slug, dst)
        return dst

    return make


# --------------------------------------------------------------------------------------------------
# The format
# --------------------------------------------------------------------------------------------------
def test_build_writes_every_preset_with_checksums_and_the_databases_hash(library, db):
    out, built = library
    assert [p.slug for p in built] == [
        "satin-gold",
        "gold-velvet",
        "rubber-to-plastic-1-3",
        "rubber-to-plastic-2-3",
        "rubber-to-plastic-3-3",
    ]
    assert sorted(p.name for p in out.iterdir()) == sorted(p.slug for p in built)  # no temporary folders left
    ident = db.identity()
    for p in built:
        meta = json.loads((p.path / "preset.json").read_text())
        assert meta["format"] == "brdfmix-preset" and meta["version"] == 1
        assert meta["recipe"]["database"]["content_hash"] == ident["content_hash"]
        assert set(meta["bakes"]) == {"height_correlated", "separable"}
        on_disk = {f.name for f in p.path.iterdir()} - {"preset.json"}
        assert set(meta["files"]) == on_disk
        for name, digest in meta["files"].items():
            assert sha256(p.path / name) == digest
    assert built[0].tags == ["gold", "metal"] and built[1].tags == ["gold", "velvet"]


def test_a_database_material_preset_recreates_that_material_exactly(library, db):
    p = library[1][0]
    recipe = p.recipe
    assert recipe["t"] == 0.0 and recipe["interest_points"]["a"] == {"gold-satin": 1.0}
    values, valid, _ = Atlas.from_recipe(recipe, db).recreate(recipe)
    want_values, want_valid = db.table("gold-satin")
    assert np.array_equal(values, want_values) and np.array_equal(valid, want_valid)
    assert p.meta["weights"] == {"gold-satin": 1.0}


def test_transition_steps_run_from_a_to_b(library):
    steps = library[1][2:]
    assert [s.recipe["t"] for s in steps] == [0.0, 0.5, 1.0]
    assert steps[0].meta["weights"] == {"black-rubber": 1.0}
    assert steps[-1].meta["weights"] == {"black-plastic-glossy": 1.0}
    mid = steps[1].meta["weights"]
    assert sum(mid.values()) == pytest.approx(1.0) and len(mid) >= 2


def test_baked_preset_renders_like_the_measured_material(library, db):
    """The preset (without the database) against the measurement: our renderer under the sky."""
    p = library[1][0]
    values, valid = db.table("gold-satin")
    sky = bridge.light_setups()["sky"]
    ref = bridge.render_reference(values, valid, size=48, lights=sky)[..., :3]
    got = bridge.render_model(p.model("height_correlated"), size=48, lights=sky)[..., :3]
    rel = np.sqrt(((got - ref) ** 2).sum() / (ref**2).sum())
    assert rel < 0.1


def test_smith_variants_differ_as_their_masking_does(library):
    """Separable Smith masks more than height-correlated, so its fit needs brighter lobes or other alphas:
    the two bakes are really different fits."""
    p = library[1][1]
    hc, sep = p.model("height_correlated"), p.model("separable")
    assert hc["smith_g"] == "height_correlated" and sep["smith_g"] == "separable"
    assert not np.array_equal(hc["lobes"], sep["lobes"])


def test_thumbnail_is_a_sphere_and_dark_materials_look_dark(library):
    img = native.read_image(str(library[1][0].thumbnail))
    assert img.shape == (96, 96, 4)
    assert img[0, 0, 3] == 0 and img[48, 48, 3] == 1
    rubber = native.read_image(str(library[1][2].thumbnail))  # black rubber: same exposure for all
    assert rubber[..., :3][rubber[..., 3] > 0].mean() < img[..., :3][img[..., 3] > 0].mean()


# --------------------------------------------------------------------------------------------------
# Round trips and reproducibility
# --------------------------------------------------------------------------------------------------
def test_round_trip_load_write_gives_identical_files(library, tmp_path):
    for p in library[1]:
        m = p.meta
        q = presets.write_preset(
            tmp_path,
            m["name"],
            {s: p.model(s) for s in p.smith_variants},
            recipe=m["recipe"],
            category=m["category"],
            tags=m["tags"],
            description=m["description"],
            weights=m["weights"],
            simplex=m["simplex"],
            fit=m["fit"],
        )
        assert snapshot(q.path) == snapshot(p.path)


def test_lut_pixels_back_to_a_model_bake_identical_files(library, tmp_path):
    """What saving a Blender material does: LUT pixels (bottom row first) + sidecar -> same bake."""
    p = library[1][1]
    exr, side = p.bake_files("separable")
    pixels = native.read_image(str(exr))[::-1]
    model = presets.model_from_lut(pixels, p.sidecar("separable"))
    e2, s2 = bridge.bake(model, tmp_path, "x")
    assert Path(e2).read_bytes() == exr.read_bytes() and Path(s2).read_bytes() == side.read_bytes()


def test_lut_pixels_of_the_wrong_size_are_refused(library):
    p = library[1][0]
    with pytest.raises(FormatError, match="LUT image is 32x5x4; expected 32x16"):
        presets.model_from_lut(np.zeros((5, 32, 4), np.float32), p.sidecar())


def test_rebuilding_gives_identical_bytes(library, db, tmp_path):
    again = presets.build_library(db, RECIPES, tmp_path)
    for a, b in zip(library[1], again):
        assert snapshot(a.path) == snapshot(b.path)


def test_rederivation_reproduces_the_baked_lut_bit_exactly(library, db):
    for p in library[1][:2]:
        check = presets.verify(p, db)  # built on this machine in this run: the same CPU paths, the same bytes
        assert set(check.files) == {
            "preset.json",
            "thumbnail.png",
            "lut-height_correlated.exr",
            "lut-height_correlated.json",
            "lut-separable.exr",
            "lut-separable.json",
        }
        assert check.identical and check.matches, check.files
        assert check.describe() == "matches (identical bytes)"


def test_rederivation_with_another_database_names_the_one_it_needs(library, tmp_path):
    rng = np.random.default_rng(3)
    for name in ("a", "b", "c"):
        native.write_merl(
            tmp_path / f"{name}.binary",
            rng.uniform(0.01, 1, (3, 90, 90, 180)).astype(np.float32),
            np.ones((90, 90, 180), np.uint8),
        )
    other = open_database(str(tmp_path))
    want = library[1][0].meta["recipe"]["database"]["content_hash"]
    with pytest.raises(InvalidArgument, match=f"re-derive needs builtin database 'builtin' .*hash {want}"):
        presets.rederive(library[1][0], other)


def test_write_refuses_to_overwrite_and_leaves_the_preset_alone(library, copy_of):
    dst = copy_of("satin-gold")
    before = snapshot(dst)
    p = library[1][1]
    with pytest.raises(InvalidArgument, match="exists"):
        presets.write_preset(dst.parent, "Satin Gold", {"separable": p.model("separable")})
    assert snapshot(dst) == before
    q = presets.write_preset(dst.parent, "Satin Gold", {"separable": p.model("separable")}, overwrite=True)
    assert q.smith_variants == ["separable"] and q.meta["recipe"] is None
    assert sorted(x.name for x in dst.parent.iterdir()) == ["satin-gold"]


def test_a_failed_write_leaves_nothing(library, tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(presets.writing, "render_thumbnail", broken)
    with pytest.raises(OSError, match="disk full"):
        presets.write_preset(tmp_path, "Half", {"separable": library[1][0].model("separable")})
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------------
# Corrupt and foreign presets: clear errors, nothing changed
# --------------------------------------------------------------------------------------------------
def _corrupt_json(d):
    (d / "preset.json").write_text('{"format": "brdfmix-preset", "version": 1,')


def _future_version(d):
    meta = json.loads((d / "preset.json").read_text())
    meta["version"] = 99
    (d / "preset.json").write_text(json.dumps(meta))


def _foreign_json(d):
    (d / "preset.json").write_text(json.dumps({"format": "someone-elses", "version": 1}))


def _missing_lut(d):
    (d / "lut-separable.exr").unlink()


def _edited_thumbnail(d):
    data = bytearray((d / "thumbnail.png").read_bytes())
    data[-20] ^= 0xFF
    (d / "thumbnail.png").write_bytes(bytes(data))


def _no_preset_json(d):
    (d / "preset.json").unlink()


def _traversing_file_entry(d):
    meta = json.loads((d / "preset.json").read_text())
    meta["files"]["../outside.png"] = meta["files"]["thumbnail.png"]
    (d / "preset.json").write_text(json.dumps(meta))


@pytest.mark.parametrize(
    "damage, words",
    [
        (_corrupt_json, "not valid JSON"),
        (_future_version, "format version 99; this brdfmix reads version 1"),
        (_foreign_json, "not a brdfmix preset"),
        (_missing_lut, "missing file 'lut-separable.exr'"),
        (_edited_thumbnail, "'thumbnail.png' does not match its checksum"),
        (_no_preset_json, "no preset.json"),
        (_traversing_file_entry, "not a plain file name"),
    ],
)
def test_damaged_presets_give_clear_errors_and_change_nothing(copy_of, damage, words):
    dst = copy_of("satin-gold")
    damage(dst)
    before = snapshot(dst.parent)
    with pytest.raises(FormatError, match=words) as err:
        presets.load_preset(dst)
    assert str(dst) in str(err.value)
    assert snapshot(dst.parent) == before


def test_listing_skips_a_damaged_preset_and_says_why(library, tmp_path):
    shutil.copytree(library[0], tmp_path / "lib")
    _missing_lut(tmp_path / "lib" / "gold-velvet")
    errors = []
    found = presets.list_presets(tmp_path / "lib", errors=errors)
    assert [p.slug for p in found] == [
        "rubber-to-plastic-1-3",
        "rubber-to-plastic-2-3",
        "rubber-to-plastic-3-3",
        "satin-gold",
    ]
    assert len(errors) == 1 and "gold-velvet" in errors[0] and "missing file" in errors[0]


def test_search_matches_name_tags_and_category(library):
    ps = library[1]
    assert [p.slug for p in ps if p.matches("gold")] == ["satin-gold", "gold-velvet"]
    assert [p.slug for p in ps if p.matches("TRANSITION rubber 2")] == ["rubber-to-plastic-2-3"]
    assert [p.slug for p in ps if p.matches("metals")] == ["satin-gold"]


@pytest.mark.parametrize(
    "entry, words",
    [
        ({"material": "gold-satin"}, "has no 'name'"),
        ({"name": "x", "material": "gold-satin", "t": 0.5}, "exactly one of"),
        ({"name": "x", "a": "gold-satin", "b": "nylon", "steps": 1}, "steps must be an integer >= 2"),
        ({"name": "x", "points": ["gold-satin", "nylon"], "t": 0.5}, "exactly one of"),
        ({"name": "x", "points": "gold-satin", "weights": [1]}, "'points' is a list of interest points"),
        ({"name": "x", "points": ["gold-satin", "nylon"]}, "with a list 'weights'"),
        ({"name": "x", "points": ["gold-satin", "nylon"], "weights": [1, 1], "a": "x"}, "without 'a' and 'b'"),
    ],
)
def test_bad_recipes_are_refused(entry, words):
    with pytest.raises(FormatError, match=words):
        presets.read_recipes(dict(RECIPES, presets=[entry]))


def test_unknown_material_in_recipes_suggests_the_closest(db, tmp_path):
    with pytest.raises(InvalidArgument, match="did you mean 'gold-satin'"):
        presets.build_library(db, dict(RECIPES, presets=[{"name": "x", "material": "gold-satni"}]), tmp_path)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------------
# Packs
# --------------------------------------------------------------------------------------------------
def test_pack_round_trip_is_identical_and_reproducible(library, tmp_path):
    z1 = presets.export_pack(library[0], tmp_path / "a.zip")
    z2 = presets.export_pack(library[1], tmp_path / "b.zip")
    assert z1.read_bytes() == z2.read_bytes()
    assert stat.S_IMODE(z1.stat().st_mode) == 0o644  # an ordinary file, not mkstemp's private one
    got = presets.import_pack(z1, tmp_path / "imported")
    assert [p.slug for p in got] == sorted(p.slug for p in library[1])
    assert snapshot(tmp_path / "imported") == snapshot(library[0])
    with pytest.raises(InvalidArgument, match="exists"):
        presets.export_pack(library[0], z1)


def test_import_refuses_existing_presets_unless_overwrite(library, tmp_path):
    z = presets.export_pack(library[0], tmp_path / "a.zip")
    presets.import_pack(z, tmp_path / "lib")
    before = snapshot(tmp_path / "lib")
    with pytest.raises(InvalidArgument, match="exists"):
        presets.import_pack(z, tmp_path / "lib")
    assert presets.import_pack(z, tmp_path / "lib", overwrite=True)
    assert snapshot(tmp_path / "lib") == before


def _zip(path, members):
    with zipfile.ZipFile(path, "w") as z:
        for name, data, mode in members:
            info = zipfile.ZipInfo(name)
            info.external_attr = mode << 16
            z.writestr(info, data)
    return path


@pytest.mark.parametrize(
    "member, words",
    [
        ("../evil.json", "not SLUG/FILE"),
        ("/tmp/evil.json", "not SLUG/FILE"),
        ("a/b/evil.json", "not SLUG/FILE"),
        ("a\\..\\evil.json", "not SLUG/FILE"),
        ("good/evil.sh", "not a preset file"),
        ("good/link.json", "link or device"),
    ],
)
def test_foreign_zips_are_refused_before_anything_is_written(library, tmp_path, member, words):
    lib = tmp_path / "lib"
    shutil.copytree(library[0], lib)
    before = snapshot(tmp_path)
    src = library[0] / "satin-gold"
    members = [(f"satin-gold/{f.name}", f.read_bytes(), stat.S_IFREG | 0o644) for f in sorted(src.iterdir())]
    mode = (stat.S_IFLNK | 0o777) if "link" in member else (stat.S_IFREG | 0o644)
    pack = _zip(tmp_path / "foreign.zip", members + [(member, b"/etc/passwd", mode)])
    before["foreign.zip"] = pack.read_bytes()
    with pytest.raises(FormatError, match=words):
        presets.import_pack(pack, lib)
    assert snapshot(tmp_path) == before


def test_a_pack_with_a_corrupt_preset_changes_nothing(library, tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    members = []
    for slug in ("gold-velvet", "satin-gold"):
        for f in sorted((library[0] / slug).iterdir()):
            data = f.read_bytes()
            if slug == "satin-gold" and f.name == "lut-separable.exr":
                data = data[:-10] + b"0123456789"
            members.append((f"{slug}/{f.name}", data, stat.S_IFREG | 0o644))
    pack = _zip(tmp_path / "bad.zip", members)
    with pytest.raises(FormatError, match="satin-gold.*'lut-separable.exr' does not match its checksum"):
        presets.import_pack(pack, lib)
    assert list(lib.iterdir()) == []


def test_not_a_zip_is_a_clear_error(tmp_path):
    bad = tmp_path / "pack.zip"
    bad.write_bytes(b"PK\x03\x04 this is not really a zip")
    with pytest.raises(FormatError, match="is not a zip file"):
        presets.import_pack(bad, tmp_path / "lib")
    assert not (tmp_path / "lib").exists()


# --------------------------------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------------------------------
def test_cli_build_list_show_export_import(library, tmp_path):
    recipes = tmp_path / "recipes.json"
    recipes.write_text(json.dumps(dict(RECIPES, presets=RECIPES["presets"][:1])))
    r = run("presets", "build", "builtin", "--from", recipes, "-o", tmp_path / "lib", "--json", "-q")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["count"] == 1
    assert snapshot(tmp_path / "lib" / "satin-gold") == snapshot(library[0] / "satin-gold")

    data = json.loads(run("presets", "list", library[0], "--json", "--search", "rubber").stdout)
    assert data["count"] == 3 and data["errors"] == []
    data = json.loads(run("presets", "show", library[0] / "gold-velvet", "--json").stdout)
    assert data["name"] == "Gold Velvet" and data["t"] == 0.4 and data["database"]["kind"] == "builtin"
    text = run("presets", "show", library[0] / "gold-velvet").stdout
    assert "Gold Velvet (blends)" in text and "t = 0.4" in text

    r = run("presets", "export", library[0], "-o", tmp_path / "p.zip", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["count"] == 5
    r = run("presets", "import", tmp_path / "p.zip", "-o", tmp_path / "in", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["count"] == 5
    assert snapshot(tmp_path / "in") == snapshot(library[0])


def test_cli_show_verify_rederives(library):
    r = run("presets", "show", library[0] / "satin-gold", "--verify", "builtin")
    assert r.returncode == 0, r.stderr
    assert "re-derived from the database: matches (identical bytes)" in r.stdout


def test_cli_errors_are_one_line(copy_of, tmp_path):
    dst = copy_of("satin-gold")
    _future_version(dst)
    r = run("presets", "show", dst)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith("brdfmix presets show: error: ") and "version 99" in r.stderr
    r = run("presets", "import", tmp_path / "missing.zip", "-o", tmp_path / "x")
    assert r.returncode == 1 and "no such file" in r.stderr


# --------------------------------------------------------------------------------------------------
# The shipped library
# --------------------------------------------------------------------------------------------------
CATEGORIES = {"metals", "paints", "metallic paints", "plastics", "fabrics", "rubbers", "woods", "stones", "transitions"}


def test_shipped_library_spans_the_categories():
    errors = []
    found = presets.list_presets(SHIPPED / "library", errors=errors)
    assert errors == []
    assert len(found) >= 24
    assert {p.category for p in found} >= CATEGORIES
    assert sum(p.category == "transitions" for p in found) >= 10
    recipes = presets.read_recipes(SHIPPED / "recipes.json")
    assert sorted(p.slug for p in found) == sorted(presets.slug(e["name"]) for e, *_ in presets.expand_recipes(recipes))
    for p in found:
        assert native.read_image(str(p.thumbnail)).shape == (96, 96, 4)
    size = sum(f.stat().st_size for f in (SHIPPED / "library").rglob("*") if f.is_file())
    assert size < 2_000_000  # small: 32 x 12 LUTs and 96 px thumbnails
    assert (SHIPPED / "contact_sheet.png").is_file()
    assert "contact_sheet.png" in (SHIPPED / "README.md").read_text()


def test_rebuilding_shipped_presets_matches_the_committed_ones_on_this_cpu(db, tmp_path):
    """The golden test of the shipped library, on whatever CPU runs it: the committed files were fitted on
    another machine, and glibc's exp/log/pow (FMA or not), numpy's and OpenBLAS's kernels differ per CPU
    in the last bit, which the lobe fit may carry much further along a flat direction (rose-gold's
    near-mirror alpha: 4e-3 relative on an AMD EPYC). The tolerance, in the units a user sees: every
    bake's alphas and LUT texels within 1e-3 relative (texels relative to their term's channel maximum),
    or else its render within CIEDE2000 0.05 at every pixel; and the recipe, weights' materials and
    simplex unchanged (the same blend). Measured here: see the printed worst values."""
    recipes = presets.read_recipes(SHIPPED / "recipes.json")
    picks = ("Satin Copper", "Rose Gold", "Lacquered Bronze", "Marble to Jade", "White Gold")
    sub = dict(recipes, presets=[e for e in recipes["presets"] if e["name"] in picks])
    assert len(sub["presets"]) == len(picks)
    for p in presets.build_library(db, sub, tmp_path):
        shipped = presets.load_preset(SHIPPED / "library" / p.slug)
        assert (p.recipe, p.meta["simplex"], sorted(p.meta["weights"])) == (
            shipped.recipe,
            shipped.meta["simplex"],
            sorted(shipped.meta["weights"]),
        ), p.slug
        assert p.smith_variants == shipped.smith_variants
        for smith in shipped.smith_variants:
            got, want = p.model(smith), shipped.model(smith)
            alpha_rel = float(np.max(np.abs(got["alphas"] - want["alphas"]) / want["alphas"]))
            terms = lambda m: np.concatenate([m["diffuse"][None], m["lobes"]])  # noqa: E731
            scale = np.abs(terms(want)).max(axis=1, keepdims=True)
            texel_rel = float(np.max(np.abs(terms(got) - terms(want)) / np.where(scale > 0, scale, 1.0)))
            c = presets.compare_models(want, got)
            print(f"{p.slug} {smith}: alphas {alpha_rel:.2e}, texels {texel_rel:.2e}, rendered dE00 {c.delta_e:.2e}")
            assert (alpha_rel <= 1e-3 and texel_rel <= 1e-3) or c.delta_e < 0.05, (p.slug, smith, c.describe())
            assert c.matches, (p.slug, smith, c.describe())


def test_tolerances_tell_an_invisible_refit_from_a_visible_change():
    """compare_models against known edits of a shipped bake (rose-gold, separable: lobe 1 unlit, lobes 2
    and 3 lit with alphas ~0.013): the unlit lobe's alpha doubled is not compared (it renders nothing);
    a lit alpha 0.5 % off is beyond the 1e-3 alpha tolerance but renders within CIEDE2000 0.05; 5 % off
    is visible (DIFFERS); lobe colours 0.05 % brighter are within the texel tolerance, 1 % brighter is
    visible (the renders differ by ~0.2 CIEDE2000)."""
    want = presets.load_preset(SHIPPED / "library" / "rose-gold").model("separable")
    assert np.abs(want["lobes"][0]).max() == 0 and np.abs(want["lobes"][1:]).max() > 0.5

    def changed(alphas=(1.0, 1.0, 1.0), lobes=1.0):
        return dict(want, alphas=want["alphas"] * np.array(alphas), lobes=want["lobes"] * lobes)

    same = presets.compare_models(want, changed())
    assert same.rule == "identical" and same.delta_e == 0.0 and same.describe() == "matches (identical bytes)"
    unlit = presets.compare_models(want, changed(alphas=(2.0, 1.0, 1.0)))
    assert unlit.rule == "tolerance" and unlit.alpha_rel == 0.0 and unlit.delta_e == 0.0
    small = presets.compare_models(want, changed(alphas=(1.0, 1.005, 1.0)))
    assert small.rule == "render" and small.alpha_rel == pytest.approx(0.005 / 1.005, rel=1e-9)
    assert 0 < small.delta_e < 0.05 and small.matches
    large = presets.compare_models(want, changed(alphas=(1.0, 1.05, 1.0)))
    assert large.rule == "differs" and large.delta_e > 0.05 and not large.matches
    assert presets.compare_models(want, changed(lobes=1.0005)).rule == "tolerance"
    brighter = presets.compare_models(want, changed(lobes=1.01))
    assert brighter.rule == "differs" and brighter.delta_e > 0.1
    assert brighter.describe().startswith("DIFFERS: rendered CIEDE2000")


def test_a_users_database_builds_presets_that_rederive_exactly(db, tmp_path, nielsen_nbrdf_dir):
    """The same build for another database (the 8 NBRDF networks of Nielsen et al.), as
    `brdfmix presets build` does for a user's folder; re-deriving needs that database, not the built-in one."""
    recipes = {
        "format": "brdfmix-recipes",
        "version": 1,
        "atlas": {"method": "mds", "auto": False, "n_components": 3, "n_neighbors": 4, "n_clusters": 3},
        "presets": [
            {"name": "Paper to Metal", "a": "yellowpaper", "b": "paintedmetal", "steps": 3, "category": "transitions"}
        ],
    }
    nielsen = open_database(nielsen_nbrdf_dir)
    built = presets.build_library(nielsen, recipes, tmp_path)
    assert [p.meta["weights"] for p in built][0] == {"yellowpaper": 1.0}
    assert built[0].recipe["database"] == nielsen.identity()
    assert presets.verify(built[1], nielsen).identical
    where = re.escape(nielsen.identity()["path"])
    with pytest.raises(InvalidArgument, match=f"re-derive needs nbrdf database '{where}' \\(8 materials"):
        presets.verify(built[1], db)
