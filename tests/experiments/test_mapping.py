"""Mapping a world: the exploration route, `autotrans map build` on a short route, the shipped map vs the truth."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from autotrans.cli import main
from autotrans.config import Config
from autotrans.errors import InputError
from autotrans.experiments.mapping import MapBuildSpec, build_map, check_route, map_quality
from autotrans.package_data import assets_dir
from autotrans.sim.worlds import load_world, parse_world
from autotrans.skills.navigation.grid import FREE, OCCUPIED
from autotrans.skills.navigation.map_io import load_map

DOCK = assets_dir() / "worlds" / "dock.json"


def _dock(**changes: object) -> dict:
    data = json.loads(DOCK.read_text(encoding="utf-8"))
    data.update(changes)
    return data


def test_the_dock_world_has_a_route_past_start_pick_and_drop():
    world = load_world("dock")
    assert len(world.route) >= 5
    points = np.array([world.start[:2], *world.route])
    for place in (world.pick, world.drop):
        # The route passes the task's points close enough for the lidar to see them, not over them.
        distances = np.hypot(points[:, 0] - place[0], points[:, 1] - place[1])
        assert distances.min() < 6.0
    check_route(world, world.route, Config().robot.base_size[1] / 2.0)


def test_a_route_through_an_obstacle_or_of_bad_points_is_refused():
    with pytest.raises(InputError, match=r"t\.json: route\[1\]: the leg from route\[0\] runs into an obstacle"):
        parse_world(_dock(route=[[20.0, 8.0], [10.0, 27.0]]), "t.json")
    with pytest.raises(InputError, match=r"route\[0\]: must be a list of 2 numbers"):
        parse_world(_dock(route=[[20.0, "x"]]), "t.json")
    with pytest.raises(InputError, match=r"route: must be a list of \[x, y\] waypoints"):
        parse_world(_dock(route={"a": 1}), "t.json")
    assert parse_world(_dock(route=[]), "t.json").route == ()


def test_a_route_too_narrow_for_the_robot_or_no_route_is_refused_before_the_world_is_built(tmp_path):
    world = parse_world(_dock(route=[[20.0, 8.0], [20.0, 2.6]]), "t.json")  # 0.45 m short of the kerb
    with pytest.raises(InputError, match=r"route\[1\] passes .* closer than the robot's half width 0\.69 m"):
        check_route(world, world.route, 0.69)
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps(_dock(route=[])), encoding="utf-8")
    with pytest.raises(InputError, match="the world has no exploration route; add 'route'"):
        build_map(MapBuildSpec(world=str(bare)))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--world", "nowhere"], "world 'nowhere': no such world"),
        (["-o", "{tmp}/map.png"], "name the file *.yaml"),
        (["-o", "{tmp}/file.txt/map.yaml"], "is a file, not a folder"),
    ],
)
def test_map_build_refuses_bad_input_with_one_line_and_exit_2(argv, message, tmp_path, capsys):
    (tmp_path / "file.txt").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "-o" not in argv:
        argv += ["-o", str(tmp_path / "map.yaml")]
    assert main(["map", "build", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


@pytest.mark.slow
def test_map_build_on_a_short_route_writes_a_map_of_the_street(tmp_path, capsys):
    world_file = tmp_path / "short.json"
    world_file.write_text(json.dumps(_dock(route=[[16.0, 8.0], [16.0, 11.0]])), encoding="utf-8")
    out = tmp_path / "maps" / "short.yaml"
    assert main(["map", "build", "--world", str(world_file), "--seed", "1", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "final odometry drift:" in printed and "after scan matching" in printed and f"wrote {out}" in printed
    assert "cells of 0.05 m" in printed and "s simulated" in printed and "s wall" in printed
    grid = load_map(out)
    assert out.with_suffix(".pgm").is_file() and grid.geometry.resolution == pytest.approx(0.05)
    # The south facade (y = 0) is a wall; the street ahead of the start (behind the lidar is unseen) is free.
    for x in (8.0, 16.0, 20.0):
        cells = grid.geometry.world_to_cell(np.array([[x, y] for y in np.arange(-0.25, 0.3, 0.05)]))
        assert (grid.data[cells] == OCCUPIED).any(), x
    cells = grid.geometry.world_to_cell(np.array([[x, 8.0] for x in np.arange(7.5, 16.0, 0.5)]))
    assert (grid.data[cells] == FREE).all()


SHIPPED = assets_dir() / "maps" / "dock.yaml"


def test_the_shipped_map_still_matches_the_world():
    grid = load_map(SHIPPED)
    world = load_world("dock")
    geometry = grid.geometry
    assert geometry.resolution == pytest.approx(0.05) and geometry.origin.yaw == 0.0
    for value in (geometry.origin.x, geometry.origin.y):  # the world's cells, not shifted ones
        assert abs(value / 0.05 - round(value / 0.05)) < 1e-6
    # It covers the block; the start, the pick point (the pile lies below the lidar) and the drop point are
    # free: the survey takes the collection bin out, since trials place it where they drop.
    x0, y0, x1, y1 = world.bounds
    assert geometry.contains_point(x0 + 0.5, y0 + 0.5) and geometry.contains_point(x1 - 0.5, 26.0)
    for x, y in (world.start[:2], world.pick):
        cells = geometry.world_to_cell(np.array([[x, y]]))
        assert grid.data[cells][0] == FREE, (x, y)
    offsets = np.arange(-0.4, 0.41, 0.05)
    around_drop = np.array([[world.drop[0] + dx, world.drop[1] + dy] for dx in offsets for dy in offsets])
    assert (grid.data[geometry.world_to_cell(around_drop)] == FREE).all()
    quality = map_quality(grid, world, (world.start[:2], *world.route), Config())
    assert quality.obstacle_not_free >= 0.95
    assert quality.wall_mapped >= 0.85 and quality.wall_cells > 2000
    assert quality.free_marked_occupied <= 0.005
    assert quality.street_free >= 0.98
    assert Path(SHIPPED.with_suffix(".pgm")).stat().st_size < 1_200_000
