"""A run's frame record (frames.npz): every field of every frame back as it was, the video
drawn from it pixel for pixel as the frames the run made, and records that cannot be read
refused by name."""

from __future__ import annotations

import dataclasses
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim.pipeline.runner import simulate
from sim.record.results import write_npz
from sim.scenario import load, loads
from sim.video import movie
from sim.video.record import FORMAT, FrameRecord, RecordError, _decode, _encode
from sim.video.renderer import Renderer
from sim.video.scene import Frame, Scene


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray):
        return (isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape
                and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    return type(a) is type(b) and a == b


def _record(data_dir: Path, block: str = "", seconds: float = 1.0) -> FrameRecord:
    """The frames of a short run of the hexagon swap at 160 x 128 (``block`` appended)."""
    text = (data_dir / "hexagon.yaml").read_text() + block
    scenario = loads(text, "hexagon.yaml").with_video(size=[160, 128])
    setup = dataclasses.replace(scenario.build(), duration=seconds)
    _, frames = simulate(setup, frames=True)
    assert frames is not None
    return frames


class _Images:
    """Stands in for the VideoWriter: keeps the frames it would encode."""

    taken: list[np.ndarray]

    def __init__(self, path: Any, **kw: Any) -> None:
        _Images.taken = []

    def __enter__(self) -> _Images:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def append(self, image: np.ndarray) -> None:
        _Images.taken.append(image.copy())


@pytest.fixture(scope="module")
def disturbed(data_dir: Path) -> FrameRecord:
    # a fault, lost messages and saturation: the HUD's longest lines and the crossed box
    return _record(data_dir, "disturbances:\n  actuation: {max_accel: 0.3}\n"
                   "  comms: {loss: 0.3}\n  faults: [{agent: 1, at: 0.5, kind: halt}]\n")


def test_every_field_of_every_frame_comes_back(disturbed, tmp_path):
    disturbed.write(tmp_path / "frames.npz")
    back = FrameRecord.read(tmp_path / "frames.npz")
    assert (back.fps, back.size, back.quality, back.count) == (
        disturbed.fps, disturbed.size, disturbed.quality, disturbed.count)
    assert len(back.frames) == len(disturbed.frames) == disturbed.count == 30
    for f in dataclasses.fields(Scene):
        assert _same(getattr(disturbed.scene, f.name), getattr(back.scene, f.name)), f.name
    for a, b in zip(disturbed.frames, back.frames, strict=True):
        for f in dataclasses.fields(Frame):
            assert _same(getattr(a, f.name), getattr(b, f.name)), f.name
    assert back.frames[-1].hud["failed"] == "a1" and back.frames[-1].failed[1]
    # stored by introspection: every field of Frame and Scene has its kind in meta
    with np.load(tmp_path / "frames.npz") as z:
        meta = json.loads(str(z["meta"]))
    assert set(meta["kinds"]["frame"]) == {f.name for f in dataclasses.fields(Frame)}
    assert set(meta["kinds"]["scene"]) == {f.name for f in dataclasses.fields(Scene)}
    # the same run gives the same bytes
    disturbed.write(tmp_path / "again.npz")
    assert (tmp_path / "again.npz").read_bytes() == (tmp_path / "frames.npz").read_bytes()


def test_frames_drawn_from_the_record_equal_the_live_ones_pixel_for_pixel(
        disturbed, tmp_path, monkeypatch):
    import imageio.v3 as iio

    # the live path: each frame the run made, drawn by one renderer in order, as a BGR array
    with Renderer(disturbed.scene, size=disturbed.size) as renderer:
        live = [renderer.draw(f, order="bgr") for f in disturbed.frames]
    disturbed.write(tmp_path / "frames.npz")
    back = FrameRecord.read(tmp_path / "frames.npz")
    monkeypatch.setattr(movie, "VideoWriter", _Images)
    poster = movie.draw_record(back, tmp_path / "v.mp4")
    assert len(_Images.taken) == len(live) == 30
    assert all(np.array_equal(a, b) for a, b in zip(_Images.taken, live, strict=True))
    assert poster == tmp_path / "v.poster.png"
    assert np.array_equal(iio.imread(poster), live[back.poster_index][:, :, ::-1])
    # negative control: the poses of one frame moved are seen in its pixels
    k = 20
    frames = list(back.frames)
    frames[k] = dataclasses.replace(frames[k], p=frames[k].p + 0.5)
    movie.draw_record(dataclasses.replace(back, frames=frames), tmp_path / "w.mp4")
    assert not np.array_equal(_Images.taken[k], live[k])
    assert np.array_equal(_Images.taken[k - 1], live[k - 1])


@dataclass(frozen=True)
class _Shown:
    """A frame of tomorrow: fields of every kind the record stores."""

    t: float
    wheels: np.ndarray  # (n, 2), one shape
    marks: np.ndarray  # (k, 2), k varies
    label: str | None
    lines: dict[str, str]
    count: int


def test_a_field_of_any_kind_is_stored_with_no_code_of_its_own():
    items = [_Shown(t=m / 30, wheels=np.full((3, 2), m, float),
                    marks=np.arange(2 * m, dtype=complex).reshape(m, 2),
                    label=None if m % 2 else f"frame {m}", lines={"b": "1", "a": str(m)},
                    count=m) for m in range(4)]
    arrays: dict[str, np.ndarray] = {}
    kinds = _encode("x", items, _Shown, arrays)
    assert kinds == {"t": "number", "wheels": "stacked", "marks": "ragged", "label": "json",
                     "lines": "json", "count": "number"}
    back = _decode("x", len(items), kinds, _Shown, arrays)
    for a, b in zip(items, back, strict=True):
        for f in dataclasses.fields(_Shown):
            assert _same(getattr(a, f.name), getattr(b, f.name)), f.name
        assert list(b.lines) == ["b", "a"]  # the HUD's order is kept


@dataclass(frozen=True)
class _Odd:
    t: float
    tags: set[str]


def test_a_field_the_record_cannot_hold_is_named():
    with pytest.raises(TypeError, match=r"_Odd.tags cannot be recorded"):
        _encode("x", [_Odd(0.0, {"a"})], _Odd, {})
    with pytest.raises(ValueError, match=r"_Shown.marks: arrays of shapes that differ"):
        _encode("x", [_Shown(0.0, np.zeros(1), np.zeros((1, 2)), None, {}, 0),
                      _Shown(0.1, np.zeros(1), np.zeros((1, 3)), None, {}, 0)], _Shown, {})


def _rewrite(path: Path, change: Any) -> None:
    """Write the record at ``path`` again with its arrays passed through ``change``."""
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    write_npz(path, arrays)


def test_records_that_cannot_be_read_are_refused_by_name(disturbed, tmp_path):
    with pytest.raises(RecordError, match="no frame record"):
        FrameRecord.read(tmp_path / "none.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(RecordError, match="not a frame record"):
        FrameRecord.read(bad)
    with zipfile.ZipFile(bad, "w") as zf:  # a zip, but no meta
        zf.writestr("x.npy", b"")
    with pytest.raises(RecordError, match="not a frame record"):
        FrameRecord.read(bad)
    old = tmp_path / "old.npz"
    disturbed.write(old)

    def format_0(arrays: dict[str, np.ndarray]) -> None:
        meta = json.loads(str(arrays["meta"]))
        arrays["meta"] = np.array(json.dumps({**meta, "format": 0}))

    _rewrite(old, format_0)
    with pytest.raises(RecordError, match=f"format 0; this rectform reads format {FORMAT}"):
        FrameRecord.read(old)
    alien = tmp_path / "alien.npz"
    disturbed.write(alien)

    def unknown_field(arrays: dict[str, np.ndarray]) -> None:
        meta = json.loads(str(arrays["meta"]))
        meta["kinds"]["frame"]["halo"] = "number"
        arrays["meta"] = np.array(json.dumps(meta))
        arrays["frame.halo"] = np.zeros(meta["frames"])

    _rewrite(alien, unknown_field)
    with pytest.raises(RecordError, match=r"not readable by this rectform.*halo"):
        FrameRecord.read(alien)
    cut = tmp_path / "cut.npz"
    disturbed.write(cut)
    _rewrite(cut, lambda arrays: arrays.pop("frame.p"))
    with pytest.raises(RecordError, match=r"not readable by this rectform.*frame\.p"):
        FrameRecord.read(cut)


def test_a_run_with_out_writes_its_frame_record(data_dir, tmp_path):
    setup = load(data_dir / "tiny.yaml").build()
    _, frames = simulate(setup, out=tmp_path)
    back = FrameRecord.read(tmp_path / "frames.npz")
    assert frames is not None and back.size == (1280, 720) and back.fps == 30
    assert back.scene.name == "tiny" and len(back.frames) == 30
