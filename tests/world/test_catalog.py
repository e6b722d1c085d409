"""The household catalog: categories and look-alike groups, textures, MuJoCo bodies (physics and
rendering), and the household files."""

from __future__ import annotations

import hashlib
import math
import os
import re
import subprocess
import sys
from collections import Counter
from itertools import combinations
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from world import textures
from world.catalog import (
    CATEGORIES,
    CUES,
    MAX_GRIP_WIDTH,
    MAX_HEIGHT,
    PALETTE,
    Instance,
    catalog,
    instance,
    lookalike_groups,
)
from world.exceptions import UnknownInstanceError
from world.household import (
    EVAL_HOUSEHOLDS,
    PRETRAIN_HOUSEHOLDS,
    HouseholdError,
    UnknownHouseholdError,
    UnknownHouseholdInstanceError,
    available_households,
    load_household,
    parse_household,
)
from world.objects import add_object, box_mesh, cylinder_mesh, sphere_mesh
from world.textures import TextureSpec, render_texture, texture_path

REPO = Path(__file__).resolve().parents[2]
GRID_SPACING = 0.5  # [m] between objects in the batch scene: far enough never to touch
SETTLE_TIME = 1.0  # [s]
MAX_TILT_DEG = 10.0
MAX_SPEED = 0.01  # [m/s]
GROUND_RGBA = [0.55, 0.45, 0.35, 1.0]  # wood-like: unlike every palette colour
REQUIRED_GROUP_CATEGORIES = ("pill_bottle", "mug", "can", "cosmetics_tube", "book", "wallet")


# --- catalog ---------------------------------------------------------------------------------


def test_catalog_has_enough_categories_and_instances() -> None:
    cat = catalog()
    per_category = Counter(inst.category for inst in cat.values())
    assert len(CATEGORIES) >= 15
    assert set(per_category) == set(CATEGORIES)
    assert len(cat) >= 120
    for name, inst in cat.items():
        assert inst.name == name
        assert re.fullmatch(rf"{inst.category}_\d\d", name), name


def test_lookalike_groups_are_one_category_with_graded_cues() -> None:
    cat = catalog()
    groups = lookalike_groups()
    assert len(groups) >= 5
    seen_cues: set[str] = set()
    for group, names in groups.items():
        members = [cat[n] for n in names]
        assert 4 <= len(members) <= 6, group
        assert len({m.category for m in members}) == 1, group
        ref = members[0]
        assert ref.cue is None, group
        assert all(m.cue in CUES for m in members[1:]), group
        for m in members[1:]:
            seen_cues.add(str(m.cue))
            # Look-alikes share noun and main colour: "the white pill bottle" fits them all ...
            assert (m.noun, m.colour) == (ref.noun, ref.colour)
            # ... and differ from the reference in exactly the recorded cue.
            differs = {
                "colour": m.accent != ref.accent,
                "pattern": m.logo != ref.logo,
                "shape": _geometry(m) != _geometry(ref),
                "text": m.text != ref.text,
            }
            assert [c for c, d in differs.items() if d] == [m.cue], m.name
    assert seen_cues == set(CUES)
    categories = {cat[names[0]].category for names in groups.values()}
    assert set(REQUIRED_GROUP_CATEGORIES) <= categories
    assert {"phone", "glasses_case"} & categories


def _geometry(inst: Instance) -> list[tuple[object, ...]]:
    return [(p.shape, p.size, p.pos, p.quat) for p in inst.parts]


def test_pattern_cues_are_logo_sized() -> None:
    for names in lookalike_groups().values():
        for n in names:
            inst = instance(n)
            if inst.cue == "pattern":
                assert 0.015 <= inst.texture.logo_size <= 0.025, n


def test_instances_are_pickable_and_physically_sane() -> None:
    for inst in catalog().values():
        (x0, y0, z0), (x1, y1, _) = inst.bounds
        assert 0.02 <= inst.mass <= 0.6, inst.name
        assert 0.5 <= inst.friction <= 1.2, inst.name
        assert inst.height <= MAX_HEIGHT, inst.name
        assert min(x1 - x0, y1 - y0) <= MAX_GRIP_WIDTH, inst.name
        assert z0 == pytest.approx(0.0, abs=1e-9), inst.name
        assert inst.footprint_radius >= max(-x0, x1, -y0, y1) - 1e-9, inst.name
        assert inst.half_extents[2] == pytest.approx(inst.height / 2)
        assert 1 <= len(inst.parts) <= 6, inst.name
        assert any(p.textured for p in inst.parts), inst.name


def test_expected_masses() -> None:
    assert 0.3 <= min(instance(n).mass for n in ("bottle_01", "bottle_05")) <= 0.5
    assert 0.03 <= instance("keys_01").mass <= 0.07
    assert 0.04 <= instance("pill_bottle_01").mass <= 0.08


def test_words_match_the_texture() -> None:
    for inst in catalog().values():
        assert inst.colour in PALETTE
        assert inst.texture.base == PALETTE[inst.colour], inst.name
        assert inst.phrase == f"{inst.colour} {inst.noun}"
        assert "_" not in inst.noun
    assert instance("pill_bottle_01").noun == "pill bottle"


def test_unknown_instance_lists_close_matches() -> None:
    with pytest.raises(KeyError) as info:
        instance("pill_botle_03")
    assert isinstance(info.value, UnknownInstanceError)
    assert "pill_bottle_03" in str(info.value)
    assert info.value.matches[0] == "pill_bottle_03"


# --- textures --------------------------------------------------------------------------------


def test_texture_generation_is_deterministic() -> None:
    spec = instance("pill_bottle_01").texture
    a, b = render_texture(spec), render_texture(spec)
    assert a.tobytes() == b.tobytes()
    png = textures.encode_png(a)
    assert png == textures.encode_png(b)
    # Another process (another str hash seed) draws the same bytes under the same key.
    code = (
        "import hashlib; from world.catalog import instance; from world import textures as t\n"
        "s = instance('pill_bottle_01').texture\n"
        "print(s.key(), hashlib.sha256(t.encode_png(t.render_texture(s))).hexdigest())\n"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, env=env, cwd=REPO, capture_output=True, text=True
    ).stdout.split()
    assert out == [spec.key(), hashlib.sha256(png).hexdigest()]
    assert instance("pill_bottle_02").texture.key() != spec.key()


def test_texture_cache_is_used_on_the_second_call(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PGA_CACHE_DIR", str(tmp_path))
    spec = instance("mug_01").texture
    path = texture_path(spec)
    assert path.parent == tmp_path / "textures"
    assert path.name.startswith(spec.key())
    data = path.read_bytes()

    def no_render(spec: TextureSpec) -> None:
        raise AssertionError("cached texture was drawn again")

    monkeypatch.setattr(textures, "render_texture", no_render)
    assert texture_path(spec) == path
    assert path.read_bytes() == data


def test_default_cache_dir_is_under_home(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("PGA_CACHE_DIR", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert textures.cache_dir() == tmp_path / ".cache" / "pga" / "textures"


def test_lookalikes_get_different_textures() -> None:
    for group, names in lookalike_groups().items():
        images = {n: render_texture(instance(n).texture).tobytes() for n in names}
        for a, b in combinations(names, 2):
            assert images[a] != images[b], (group, a, b)


def test_import_does_no_work(tmp_path: Path) -> None:
    code = (
        "import world.catalog, world.textures, world.objects, world.household\n"
        "assert world.catalog._catalog.cache_info().currsize == 0\n"
    )
    env = {**os.environ, "PGA_CACHE_DIR": str(tmp_path / "cache")}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=REPO)
    assert not (tmp_path / "cache").exists()


# --- MuJoCo bodies ---------------------------------------------------------------------------


def _ground_spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.visual.headlight.ambient = [0.6, 0.6, 0.6]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    spec.visual.headlight.specular = [0.1, 0.1, 0.1]
    spec.worldbody.add_geom(
        name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], rgba=GROUND_RGBA
    )
    return spec


@pytest.fixture(scope="module")
def settled(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[mujoco.MjModel, mujoco.MjData, list[str]]:
    """Every instance on one ground plane, simulated for SETTLE_TIME."""
    cache = tmp_path_factory.mktemp("cache")
    names = sorted(catalog())
    spec = _ground_spec()
    cols = math.ceil(math.sqrt(len(names)))
    for i, name in enumerate(names):
        pos = (GRID_SPACING * (i % cols), GRID_SPACING * (i // cols), 0.0)
        add_object(spec, spec.worldbody, instance(name), name, pos=pos, cache_dir=cache)
    model = spec.compile()
    data = mujoco.MjData(model)
    while data.time < SETTLE_TIME:
        mujoco.mj_step(model, data)
    return model, data, names


def test_every_instance_rests_upright_without_warnings(
    settled: tuple[mujoco.MjModel, mujoco.MjData, list[str]],
) -> None:
    model, data, names = settled
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    for name in names:
        z_axis = data.body(name).xmat.reshape(3, 3)[:, 2]
        tilt = math.degrees(math.acos(min(1.0, z_axis[2])))
        speed = np.linalg.norm(data.joint(f"{name}_free").qvel[:3])
        assert tilt < MAX_TILT_DEG, name
        assert speed < MAX_SPEED, name
        assert abs(data.body(name).xpos[2]) < 0.001, name  # neither sank nor jumped
        assert model.body(name).mass[0] == pytest.approx(instance(name).mass)


def test_every_instance_renders_in_its_colour(
    settled: tuple[mujoco.MjModel, mujoco.MjData, list[str]],
) -> None:
    model, data, names = settled
    palette_names = list(PALETTE)
    palette = np.array([PALETTE[c] for c in palette_names], dtype=float)
    rgb = mujoco.Renderer(model, 120, 160)
    seg = mujoco.Renderer(model, 120, 160)
    seg.enable_segmentation_rendering()
    hidden = mujoco.MjvOption()
    hidden.geomgroup[2] = 0  # objects' visual geoms off: the bare ground
    try:
        for name in names:
            inst = instance(name)
            cam = mujoco.MjvCamera()
            cam.lookat[:] = data.body(name).xpos + np.array([0.0, 0.0, inst.height / 2])
            cam.distance, cam.elevation, cam.azimuth = 0.35, -45.0, 180.0
            rgb.update_scene(data, camera=cam)
            image = rgb.render().astype(float)
            rgb.update_scene(data, camera=cam, scene_option=hidden)
            background = rgb.render().astype(float)
            seg.update_scene(data, camera=cam)
            ids = seg.render()
            body = model.body(name).id
            is_geom = ids[..., 1] == mujoco.mjtObj.mjOBJ_GEOM
            geom_body = np.where(is_geom, model.geom_bodyid[np.maximum(ids[..., 0], 0)], -1)
            mask = geom_body == body
            assert mask.sum() > 100, name
            diff = np.abs(image[mask] - background[mask]).sum(axis=1)
            assert np.mean(diff > 20) > 0.5, name  # the object is drawn, not the ground
            main = next(i for i, p in enumerate(inst.parts) if p.textured)
            main_mask = (ids[..., 0] == model.geom(f"{name}/v{main}").id) & is_geom
            median = np.median(image[main_mask], axis=0)
            nearest = _colour_name(median, palette_names, palette)
            assert nearest == inst.colour, (name, median)
    finally:
        rgb.close()
        seg.close()


def _signed_volume(vert: np.ndarray, face: np.ndarray) -> float:
    v0, v1, v2 = vert[face[:, 0]], vert[face[:, 1]], vert[face[:, 2]]
    return float(np.einsum("ij,ij->i", v0, np.cross(v1, v2)).sum() / 6)


def test_meshes_are_closed_outward_and_mapped_like_the_texture() -> None:
    wrap = instance("pill_bottle_01").texture
    cyl = cylinder_mesh(0.02, 0.05, wrap)
    assert _signed_volume(cyl.vert, cyl.face) == pytest.approx(math.pi * 0.02**2 * 0.1, rel=0.01)
    # Side: u grows counter-clockwise seen from above (text reads left to right from outside),
    # v = 0 on the top rim.
    side = [i for i, f in enumerate(cyl.face) if np.ptp(cyl.vert[f, 2]) > 0]
    for i in side:
        xyz, uv = cyl.vert[cyl.face[i]], cyl.texcoord[cyl.face_texcoord[i]]
        angle = np.unwrap(np.arctan2(xyz[:, 1], xyz[:, 0]))
        assert np.corrcoef(angle, uv[:, 0])[0, 1] > 0.99
        assert np.all((xyz[:, 2] > 0) == (uv[:, 1] < 0.5))
    net = instance("book_01").texture
    x, y, z = net.dims
    box = box_mesh((x / 2, y / 2, z / 2), net)
    assert _signed_volume(box.vert, box.face) == pytest.approx(x * y * z)
    top = [i for i, f in enumerate(box.face) if np.all(box.vert[f, 2] > 0)]
    for i in top:
        xyz, uv = box.vert[box.face[i]], box.texcoord[box.face_texcoord[i]]
        # +x to the right (u up), +y up the image (v down).
        assert np.all(np.sign(xyz[:, 0]) == np.sign(uv[:, 0] - 0.5))
        assert np.all(np.sign(xyz[:, 1]) == -np.sign(uv[:, 1] - 0.5))
    ball = sphere_mesh(0.03)
    assert _signed_volume(ball.vert, ball.face) == pytest.approx(
        4 / 3 * math.pi * 0.03**3, rel=0.02
    )


def test_textures_fit_their_parts() -> None:
    """A texture's physical size is the textured part's, so prints are not stretched."""
    for inst in catalog().values():
        (part,) = [p for p in inst.parts if p.textured]
        dims = inst.texture.dims
        if part.shape == "cylinder":
            r, half = part.size
            assert dims == pytest.approx((2 * math.pi * r, 2 * half)), inst.name
        elif part.shape == "box":
            assert dims == pytest.approx(tuple(2 * s for s in part.size)), inst.name
        else:
            assert dims == pytest.approx(part.size), inst.name


def test_same_instance_twice_shares_assets(tmp_path: Path) -> None:
    spec = _ground_spec()
    inst = instance("pill_bottle_01")
    add_object(spec, spec.worldbody, inst, "a", pos=(0, 0, 0), cache_dir=tmp_path)
    add_object(spec, spec.worldbody, inst, "b", pos=(0.2, 0, 0), cache_dir=tmp_path)
    model = spec.compile()
    assert model.ntex == 1 and model.nmat == 1
    assert model.nmesh == sum(p.textured for p in inst.parts)
    assert model.geom("a/c0").contype == 1 and model.geom("a/v0").contype == 0
    assert model.geom("b/c0").group == 3 and model.geom("b/v0").group == 2
    assert model.geom("a/v0").type == mujoco.mjtGeom.mjGEOM_MESH
    assert model.geom("a/c0").condim == 4
    assert model.geom("a/c0").friction[0] == pytest.approx(inst.friction)
    assert model.joint("a_free").type == mujoco.mjtJoint.mjJNT_FREE
    assert model.mesh_texcoordnum[0] > 0


# --- households ------------------------------------------------------------------------------


def test_all_households_ship_and_validate() -> None:
    names = available_households()
    assert {"demo", *EVAL_HOUSEHOLDS, *PRETRAIN_HOUSEHOLDS} <= set(names)
    for name in names:
        h = load_household(name)
        assert h.name == name
        for obj in h.personal_objects:
            assert obj.paraphrases and obj.heldout_paraphrases
            assert not obj.name.startswith("my ")
    demo = load_household("demo")
    assert [i.name for i in demo.instances] == list(demo.instance_names)
    assert demo.instance("pill_bottle_03").category == "pill_bottle"
    assert demo.personal_object("pill_bottle_03").name == "sleeping pills"  # type: ignore[union-attr]
    with pytest.raises(KeyError, match="did you mean: pill_bottle_03"):
        demo.instance("pill_botle_03")
    assert "pill_bottle_03" in demo.unknown_instance_message("Pill bottle 3")
    assert [o.name for o in demo.owners] == ["Alex", "Sam"] and demo.default_speaker == "Alex"
    assert 5 <= len(demo.personal_objects) <= 8 and 20 <= len(demo.others) <= 30


def test_evaluation_households_have_lookalikes_of_personal_objects() -> None:
    for name in EVAL_HOUSEHOLDS:
        h = load_household(name)
        assert 7 <= len(h.personal_objects) <= 9, name
        assert 25 <= len(h.others) <= 35, name
        groups = {instance(o.instance).lookalike_group for o in h.personal_objects}
        categories = {instance(o.instance).category for o in h.personal_objects}
        assert len(groups) >= 5 and len(categories) >= 5, name
        cues = {instance(o.instance).cue for o in h.personal_objects}
        assert len(cues) >= 4, name  # the targets' cues vary (None: a group's reference)
        for obj in h.personal_objects:
            assert len(h.lookalikes_in_home(obj.instance)) >= 3, (name, obj.name)


def test_pretrain_households_share_no_instance_with_evaluation() -> None:
    evaluation = {i for n in EVAL_HOUSEHOLDS for i in load_household(n).instance_names}
    for name in PRETRAIN_HOUSEHOLDS:
        h = load_household(name)
        assert 30 <= len(h.instance_names) <= 40, name
        assert h.owners
        assert not set(h.instance_names) & evaluation, name


def _minimal(**changes: object) -> dict[str, object]:
    data: dict[str, object] = {
        "owners": {
            "Alex": {
                "objects": [
                    {
                        "name": "sleeping pills",
                        "instance": "pill_bottle_03",
                        "paraphrases": ["sleep medication"],
                        "heldout_paraphrases": ["the medicine that helps me sleep"],
                    }
                ]
            },
            "Sam": {"objects": []},
        },
        "others": ["pill_bottle_01", "mug_01"],
    }
    data.update(changes)
    return data


def test_unknown_instance_in_household_lists_close_matches() -> None:
    data = _minimal()
    data["owners"]["Alex"]["objects"][0]["instance"] = "pill_botle_03"  # type: ignore[index]
    with pytest.raises(UnknownHouseholdInstanceError) as info:
        parse_household(data, "demo")
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    assert "'pill_botle_03'" in message and "'demo'" in message
    assert "owners.Alex.objects[0]" in message
    assert "did you mean: pill_bottle_03" in message
    with pytest.raises(UnknownHouseholdInstanceError, match=r"others\[1\].*mug_01"):
        parse_household(_minimal(others=["pill_bottle_01", "mug_1"]), "demo")


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"others": ["mug_01", "mug_01"]}, "duplicate instance 'mug_01'.*listed twice"),
        ({"others": ["pill_bottle_03"]}, "personal object and must not also be listed in others"),
        ({"others": None}, "expected a list"),
        ({"colour": "red"}, "unknown field"),
        ({"default_speaker": "Kim"}, "not an owner"),
    ],
)
def test_household_validation(changes: dict[str, object], pattern: str) -> None:
    with pytest.raises(HouseholdError, match=pattern):
        parse_household(_minimal(**changes), "demo")


def test_household_validation_of_personal_objects() -> None:
    two_owners = _minimal()
    obj = dict(two_owners["owners"]["Alex"]["objects"][0])  # type: ignore[index]
    two_owners["owners"]["Sam"]["objects"] = [obj]  # type: ignore[index]
    with pytest.raises(HouseholdError, match="two personal objects"):
        parse_household(two_owners, "demo")
    missing = _minimal()
    del missing["owners"]["Alex"]["objects"][0]["paraphrases"]  # type: ignore[index]
    with pytest.raises(HouseholdError, match=r"objects\[0\].*missing field.*paraphrases"):
        parse_household(missing, "demo")
    no_owners = _minimal()
    del no_owners["owners"]
    with pytest.raises(HouseholdError, match=r"missing field.*owners"):
        parse_household(no_owners, "demo")
    leaked = _minimal()
    leaked["owners"]["Alex"]["objects"][0]["heldout_paraphrases"] = ["sleep medication"]  # type: ignore[index]
    with pytest.raises(HouseholdError, match="never be used in training"):
        parse_household(leaked, "demo")


def test_a_household_is_named_not_given_as_a_path(tmp_path: Path) -> None:
    outside = tmp_path / "elsewhere.yaml"
    outside.write_text("owners: []\nothers: []\n")
    for name in (f"../../../../../../{outside.with_suffix('')}", "", ".hidden", "a/b"):
        with pytest.raises(UnknownHouseholdError):
            load_household(name)


def test_a_household_file_that_is_not_yaml_text_is_a_household_error(tmp_path: Path) -> None:
    from world.household import load_household_file

    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(128, 256)))
    deep = tmp_path / "deep.yaml"
    deep.write_text("owners: " + "[" * 5000 + "]" * 5000 + "\n")
    for path, says in ((binary, "is not text"), (deep, "nested too deeply"),
                       (tmp_path / "missing.yaml", "cannot read")):  # fmt: skip
        with pytest.raises(HouseholdError, match=says):
            load_household_file(path)


def test_unknown_household_lists_available() -> None:
    with pytest.raises(UnknownHouseholdError) as info:
        load_household("kimm")
    assert isinstance(info.value, ValueError)
    for name in ("demo", "kim", "garcia"):
        assert name in str(info.value)


def _colour_name(rgb: np.ndarray, names: list[str], palette: np.ndarray) -> str:
    """The palette name a person would give a shaded colour: by hue for saturated colours,
    by brightness for white / grey / black (shading changes brightness, not hue)."""
    import colorsys

    h, s, v = colorsys.rgb_to_hsv(*(np.asarray(rgb, float) / 255.0))
    hsv = [colorsys.rgb_to_hsv(*(p / 255.0)) for p in palette]
    neutral = {"white", "grey", "black"}
    if s < 0.25 or v < 0.18:
        return "white" if v > 0.62 else "grey" if v > 0.3 else "black"
    best, best_d = "", 9.0
    for name, (ph, _ps, pv) in zip(names, hsv, strict=True):
        if name in neutral:
            continue
        dh = min(abs(h - ph), 1 - abs(h - ph))
        d = dh + 0.25 * abs(v - pv) * (name == "brown" or v < 0.55)
        if d < best_d:
            best, best_d = name, d
    return best
