"""Map files: the bundled maps, the format's validation and its error messages."""

import json
import textwrap

import numpy as np
import pytest
import shapely

from sharewalk.models import WalkerGeometry, initial_state
from sharewalk.planning import MapError, bundled_maps, load_bundled_map, load_map, parse_map
from sharewalk.planning.planner import free_space
from sharewalk.sim import World


def _map(**over):
    data = {
        "name": "box",
        "boundary": {"polygon": [[0, 0], [6, 0], [6, 4], [0, 4]]},
        "obstacles": [{"name": "table", "polygon": [[2, 1.5], [3, 1.5], [3, 2.5], [2, 2.5]]}],
        "places": {"a": [1, 1], "b": [5, 3]},
    }
    data.update(over)
    return data


def test_bundled_maps_are_listed_and_load():
    assert bundled_maps() == ["department", "lab"]
    lab = load_bundled_map("lab")
    assert lab.name == "lab"
    assert [n for n in lab.obstacle_names if n.startswith("table")] == ["table_1", "table_2", "table_3"]
    dep = load_bundled_map("department")
    for place in ("restrooms", "room_b", "entrance", "lab", "office", "crossing"):
        assert place in dep.places
    assert dep.boundary is not None and len(dep.obstacles) > 10


@pytest.mark.parametrize("name", ["lab", "department"])
def test_bundled_places_leave_room_for_the_walker(name):
    """Every place lies in the free area inflated by the footprint radius and margin."""
    m = load_bundled_map(name)
    space = free_space(m, WalkerGeometry().footprint_radius + 0.15)
    for place, (x, y) in m.places.items():
        assert space.contains(x, y), place


def test_load_map_from_file_round_trip(tmp_path):
    path = tmp_path / "room.toml"
    path.write_text(textwrap.dedent("""
        # a small room
        name = "room"
        description = "one table"
        [boundary]
        polygon = [[0, 0], [5, 0], [5, 4], [0, 4], [0, 0]]  # closing vertex repeated
        [[obstacles]]
        polygon = [[2, 3], [3, 3], [3, 2], [2, 2]]          # clockwise
        [places]
        door = [0.8, 0.8]
    """))
    m = load_map(path)
    assert m.name == "room" and m.description == "one table"
    assert m.places["door"] == (0.8, 0.8)
    assert m.obstacle_names == ("obstacle_0",)
    assert m.boundary.shape == (4, 2)
    assert shapely.Polygon(m.obstacles[0]).exterior.is_ccw  # stored counter-clockwise
    out = m.to_json()
    json.dumps(out)
    assert out["places"] == [{"name": "door", "x": 0.8, "y": 0.8}]
    assert out["obstacles"][0]["polygon"][0] == m.obstacles[0][0].tolist()


def test_obstacle_polygons_measure_the_walls_for_world():
    """World's clearance against obstacles plus wall strips equals the footprint's
    distance to the nearest of the table and the boundary."""
    m = parse_map(_map())
    world = World(m.obstacle_polygons())
    assert len(m.obstacle_polygons()) == 1 + 4 and len(m.obstacle_polygons(include_walls=False)) == 1
    geom = WalkerGeometry()
    pose = np.array([[0.9, 3.3, 0.3]])
    c = world.clearance(geom, initial_state(pose))
    cx, cy = geom.footprint_centre(initial_state(pose))
    p = shapely.Point(float(cx[0]), float(cy[0]))
    expected = min(shapely.Polygon(m.boundary).exterior.distance(p), shapely.Polygon(m.obstacles[0]).distance(p))
    assert c[0] == pytest.approx(expected - geom.footprint_radius, abs=1e-12)


@pytest.mark.parametrize(("data", "key", "words"), [
    ({"name": None}, "name", "missing"),
    ({"name": 3}, "name", "non-empty string"),
    ({"places": None}, "places", "missing"),
    ({"places": {}}, "places", "at least one"),
    ({"places": {"a": [1, "x"]}}, "places.a", "two numbers"),
    ({"places": {"a": [1, True]}}, "places.a", "two numbers"),
    ({"places": {"a": [2.5, 2.0]}}, "places.a", "inside obstacles[0] 'table'"),
    ({"places": {"a": [7, 1]}}, "places.a", "not inside the boundary"),
    ({"obstacles": [{"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}]}, "obstacles[0].polygon", "not simple"),
    ({"obstacles": [{"polygon": [[1, 1], [2, 1]]}]}, "obstacles[0].polygon", "at least 3"),
    ({"obstacles": [{"polygon": [[1, 1], [2, 1], [2, 1], [1, 2]]}]}, "obstacles[0].polygon", "coincide"),
    ({"obstacles": [{"polygon": [[1, 1], [2, 2], [3, 3]]}]}, "obstacles[0].polygon", "no area"),
    ({"obstacles": [{"polygon": "square"}]}, "obstacles[0].polygon", "list of [x, y]"),
    ({"obstacles": [{"name": "t"}]}, "obstacles[0].polygon", "missing"),
    ({"obstacles": [{"polygon": [[1, 1], [2, 1], [2, 2]], "height": 1}]}, "obstacles[0].height", "unknown key"),
    ({"obstacles": [{"polygon": [[10, 10], [11, 10], [11, 11]]}]}, "obstacles[0]", "outside the boundary"),
    ({"obstacles": {"polygon": [[1, 1], [2, 1], [2, 2]]}}, "obstacles", "array of tables"),
    ({"boundary": {"vertices": []}}, "boundary.polygon", "missing"),
    ({"boundary": [[0, 0], [1, 0], [1, 1]]}, "boundary", "table"),
    ({"colour": "red"}, "colour", "unknown key"),
])
def test_malformed_maps_name_the_key(data, key, words):
    raw = _map(**data)
    raw = {k: v for k, v in raw.items() if v is not None}
    with pytest.raises(MapError) as info:
        parse_map(raw, source="bad.toml")
    message = str(info.value)
    assert f"bad.toml: {key}: " in message
    assert words in message
    assert any(k == key for k, _ in info.value.problems)


def test_all_problems_are_reported_at_once():
    raw = _map(name=None, places={"a": [2.5, 2.0], "b": "x"})
    raw.pop("name")
    with pytest.raises(MapError) as info:
        parse_map(raw)
    keys = [k for k, _ in info.value.problems]
    assert keys == ["name", "places.a", "places.b"]
    assert len(str(info.value).splitlines()) == 3


def test_file_errors(tmp_path):
    with pytest.raises(MapError, match="cannot read the map file"):
        load_map(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(MapError, match=r"bad\.toml: not valid TOML"):
        load_map(bad)
    with pytest.raises(MapError, match="no bundled map named 'moon'"):
        load_bundled_map("moon")


def test_map_without_boundary_is_unbounded():
    raw = _map()
    raw.pop("boundary")
    m = parse_map(raw)
    assert m.boundary is None and m.inside_boundary(100.0, -50.0)
    assert len(m.obstacle_polygons()) == 1


def test_map_spec_documents_the_format():
    """The pydantic model of the first stage: strict, unknown keys forbidden, and a JSON
    schema with the polygons and points as arrays."""
    from sharewalk.planning.maps import MapSpec

    schema = MapSpec.model_json_schema()
    assert schema["additionalProperties"] is False and schema["required"] == ["name", "places"]
    assert MapSpec.model_config["strict"] and MapSpec.model_config["allow_inf_nan"] is False
    obstacle = schema["$defs"]["ObstacleSpec"]
    assert obstacle["additionalProperties"] is False and obstacle["properties"]["polygon"]["type"] == "array"


def test_checks_across_keys_use_the_valid_parts():
    """With an invalid obstacle before it, a place inside a later obstacle still names
    that obstacle by its index in the file; an obstacle with an unknown key is still
    checked against the places; problems come in file order."""
    raw = _map(obstacles=[{"polygon": "square"},
                          {"name": "desk", "polygon": [[4, 2], [5, 2], [5, 3], [4, 3]], "colour": "red"}],
               places={"a": [4.5, 2.5], "b": [9, 1], "c": [1, 1]})
    with pytest.raises(MapError) as info:
        parse_map(raw, source="bad.toml")
    assert info.value.problems == [
        ("obstacles[0].polygon", "expected a list of [x, y] vertices [m], got str"),
        ("obstacles[1].colour", "unknown key; expected 'name' or 'polygon'"),
        ("places.a", "(4.5, 2.5) is inside obstacles[1] 'desk'; expected a point in free space"),
        ("places.b", "(9, 1) is not inside the boundary; expected a point in free space"),
    ]


def test_other_mappings_and_sequences_are_accepted():
    """Python callers may pass a map's read-only places or tuples of tables."""
    m = parse_map(_map())
    again = parse_map({"name": "copy", "boundary": {"polygon": m.boundary},
                       "obstacles": tuple({"polygon": p} for p in m.obstacles), "places": m.places})
    assert again.places == m.places and np.array_equal(again.obstacles[0], m.obstacles[0])
