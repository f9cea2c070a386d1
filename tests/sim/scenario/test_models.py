"""The schema: every field documented, the video override checked like the file, the
expect block's stall fields, and the agent limit."""

from __future__ import annotations

import pytest

from sim.scenario import MAX_AGENTS, Expect, Scenario, ScenarioError, json_schema, load, loads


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


def test_expect_stall_fields_default_and_validate(kit):
    assert Expect().no_stall is None and Expect().stall_window == 5.0
    setup = loads(kit.HEX + "  no_stall: true\n  stall_window: 2.5\n").build()
    assert setup.expect.no_stall is True and setup.expect.stall_window == 2.5
    text = kit.HEX + "  stall_window: 0\n"
    with pytest.raises(ScenarioError) as info:
        loads(text, source="bad.yaml")
    assert str(info.value) == (f"bad.yaml:{kit.line_of(text, 'stall_window:')}: "
                               "expect.stall_window: got 0; allowed: greater than 0")
    with pytest.raises(ScenarioError, match=r"expect.no_stall: got 'yes'; allowed: a valid "
                       "boolean"):
        loads(kit.HEX + "  no_stall: 'yes'\n")
    described = json_schema()["$defs"]["Expect"]["properties"]["stall_window"]["description"]
    assert "a pair held at a barrier while the formation error's low, at the pace it fell " \
        "from one window to the next, would not reach settle_tolerance" in described


def test_agent_count_is_capped(kit):
    at_cap = kit.mutate(kit.HEX, lambda d: d["agents"].update(count=MAX_AGENTS, heading=0.0))
    assert loads(at_cap).agents.count == MAX_AGENTS  # the schema takes it
    text = kit.edit(kit.HEX, "  count: 6", "  count: 1000000000")
    with pytest.raises(ScenarioError) as info:
        loads(text, source="bad.yaml")
    assert str(info.value) == (f"bad.yaml:{kit.line_of(text, 'count:')}: agents.count: got "
                               f"1000000000; allowed: less than or equal to {MAX_AGENTS}")
