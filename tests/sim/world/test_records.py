"""The audit decode's body table: every body id finds its code, colliding slots included;
the compiled transfer's layout of pymunk's buffers is checked."""

from __future__ import annotations

import numpy as np
import pytest

from sim.world import records
from sim.world.cpbody import LayoutError
from sim.world.records import _slot, code_table


def test_every_id_finds_its_code_and_an_absent_id_an_empty_slot() -> None:
    rng = np.random.default_rng(0)
    # Addresses 16 bytes apart (as malloc's), and a run whose low bits collide.
    ids = np.concatenate([0x7F0000000000 + 16 * rng.permutation(5000)[:700],
                          0x7F1000000000 + (np.arange(64) << 20)]).astype(np.uintp)
    code = rng.permutation(len(ids)).astype(np.int64)
    keys, values = code_table(ids, code)
    assert len(keys) >= 4 * len(ids)
    got = [values[_slot(keys, np.int64(x))] for x in ids]
    np.testing.assert_array_equal(got, code)
    absent = _slot(keys, np.int64(0x7E0000000000))
    assert keys[absent] == 0 and values[absent] == -1


def test_a_wrong_buffer_offset_is_refused_naming_the_struct(
        monkeypatch: pytest.MonkeyPatch) -> None:
    records.check_layout()  # the installed pymunk's layout
    monkeypatch.setattr(records, "_DATA", np.uintp(16))
    with pytest.raises(LayoutError, match=r"pmIntArray has its length at byte 0 and its data "
                                          r"at byte 8 .* reads them at 0 and 16"):
        records.check_layout()
