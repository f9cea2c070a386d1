"""``rectform render``: a finished run's MP4 and poster drawn again from its frame record,
without simulating, byte for byte as ``rectform run --video`` wrote them; input it cannot
use refused with exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

import sim.pipeline.runner
from sim.cli import main


@pytest.fixture(scope="module")
def finished(data_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """tmp/out/tiny and tmp/tiny.mp4: tiny run with --out and --video at 320 x 240."""
    tmp = tmp_path_factory.mktemp("finished")
    assert main(["run", str(data_dir / "tiny.yaml"), "--out", str(tmp / "out"),
                 "--video", str(tmp / "tiny.mp4"), "--size", "320x240", "--no-plot",
                 "--no-progress"]) == 0
    return tmp


def test_render_redraws_the_video_of_run_byte_for_byte(finished, tmp_path, monkeypatch,
                                                       capsys):
    import imageio.v3 as iio

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("render simulated")

    monkeypatch.setattr(sim.pipeline.runner, "Simulation", never)
    again = tmp_path / "again.mp4"
    assert main(["render", str(finished / "out" / "tiny"), "--video", str(again)]) == 0
    assert f"video: {again}, poster: {tmp_path / 'again.poster.png'}" in capsys.readouterr().out
    assert again.read_bytes() == (finished / "tiny.mp4").read_bytes()
    assert ((tmp_path / "again.poster.png").read_bytes()
            == (finished / "tiny.poster.png").read_bytes())
    # another size and camera: another video of the same frames
    small = tmp_path / "small.mp4"
    assert main(["render", str(finished / "out" / "tiny"), "--video", str(small),
                 "--size", "160x128", "--camera", "follow"]) == 0
    assert iio.imread(small).shape == (30, 128, 160, 3)
    # by default beside the record, named for the scenario
    assert main(["render", str(finished / "out" / "tiny")]) == 0
    assert ((finished / "out" / "tiny" / "tiny.mp4").read_bytes()
            == (finished / "tiny.mp4").read_bytes())


@pytest.mark.parametrize(("args", "message"), [
    (["{missing}"], "no frame record (a run with --out writes OUT/<name>/frames.npz)"),
    (["{corrupt}"], "not a frame record"),
    (["{run}", "--size", "330x240"], "--size: got 330x240; allowed: a video size whose "
                                     "sides are multiples of 16"),
    (["{run}", "--size", "32x32"], "at least 64x48"),
])
def test_render_refuses_what_it_cannot_draw(finished, tmp_path, capsys, args, message):
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "frames.npz").write_bytes(b"PK\x03\x04 truncated")
    argv = ["render"] + [a.format(missing=tmp_path / "nothing", corrupt=corrupt,
                                  run=finished / "out" / "tiny") for a in args]
    assert main([*argv, "--video", str(tmp_path / "x.mp4")]) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.glob("*.mp4"))


@pytest.mark.parametrize(("args", "message"), [
    (["--size", "640"], "allowed: WIDTHxHEIGHT"),
    (["--camera", "orbit"], "invalid choice: 'orbit'"),
])
def test_render_options_outside_their_choices_exit_2(finished, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(["render", str(finished / "out" / "tiny"), *args])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
