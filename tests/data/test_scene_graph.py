from pathlib import Path

from hitlgrasp.data.scene_graph import (
    build_scene_graph,
    collision_free_objects,
    grasp_surface,
    transitive_closure,
)
from hitlgrasp.data.vmrd import read_scene


def test_paper_example_full_graph(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    graph = build_scene_graph(scene)
    assert graph.holds(1, "on", 2) and graph.holds(2, "on", 3)
    assert graph.holds(1, "on", 3)  # phone on notebook: only in the full graph
    assert graph.holds(3, "under", 1)
    # the apple is right of every stacked object; stacked pairs get no left/right
    assert all(graph.holds(4, "right", i) for i in (1, 2, 3))
    assert not graph.holds(1, "left", 2) and not graph.holds(2, "right", 1)
    assert graph.stack_depth(1) == 3


def test_paper_example_surface_and_collision_free(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    graph = build_scene_graph(scene)
    # grasps: phone, notebook, apple
    assert grasp_surface(scene, graph) == [True, False, True]
    assert collision_free_objects(scene, graph) == [1, 4]


def test_transitive_closure_long_chain():
    closed = transitive_closure({(1, 2), (2, 3), (3, 4)})
    assert closed == {(1, 2), (2, 3), (3, 4), (1, 3), (2, 4), (1, 4)}


def test_paper_example_without_apple_phone_is_only_collision_free(vmrd_root: Path):
    scene = read_scene(vmrd_root, "00001")
    scene.objects = [o for o in scene.objects if o.name != "apple"]
    scene.grasps = [g for g in scene.grasps if g.object_index != 4]
    graph = build_scene_graph(scene)
    assert collision_free_objects(scene, graph) == [1]
    notebook_surface = [s for s, g in zip(grasp_surface(scene, graph), scene.grasps) if g.object_index == 3]
    assert notebook_surface == [False]
