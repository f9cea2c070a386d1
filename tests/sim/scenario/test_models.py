"""The schema: every field documented, and the video override checked like the file."""

from __future__ import annotations

import pytest

from sim.scenario import Scenario, ScenarioError, json_schema, load


def test_json_schema_documents_every_field():
    schema = json_schema()
    assert schema["title"] == "rectform scenario" and "$schema" in schema
    assert set(schema["properties"]) == set(Scenario.model_fields)
    assert set(schema["required"]) == {"agents", "formation", "sensing", "gains", "timing"}
    blocks = [schema, *schema["$defs"].values()]
    for block in blocks:
        assert block.get("additionalProperties") is False, block.get("title")
        for name, prop in block.get("properties", {}).items():
            assert prop.get("description"), (block.get("title"), name)


def test_with_video_replaces_fields_checked_like_the_file(kit):
    sc = load(kit.DATA / "hexagon.yaml")
    small = sc.with_video(size=(640, 480), fps=24)
    assert small.video.size == (640, 480) and small.video.fps == 24
    assert sc.video.size == (1280, 720)  # the loaded scenario is unchanged
    assert small.source == sc.source and small.build().video.fps == 24
    with pytest.raises(ScenarioError) as e:
        sc.with_video(size=(640, 470), fps=0)
    assert str(e.value).splitlines() == [
        "command line: video.fps: got 0; allowed: greater than or equal to 1",
        "command line: video.size[1]: got 470; allowed: a multiple of 16"]
    with pytest.raises(ScenarioError, match=r"unknown key 'colour'; allowed keys: fps, size"):
        sc.with_video(colour="red")
