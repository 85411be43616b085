"""balance-sim soak: memory after warm-up over ~20 s of simulated cycles (a double)."""

import pytest
from doubles import HoldFactory, standing_scenario

from balance_sim.cli import main
from balance_sim.commands import soak
from balance_sim.scenario import load_scenario

SCENARIO = standing_scenario(
    "soakme",
    2.0,
    '[[fault]]\ntime = 1.0\nkind = "push"\nforce = [-20.0, 0.0, 0.0]\nduration = 0.2\n',
)


def test_memory_does_not_grow_over_20_simulated_seconds(tmp_path):
    p = tmp_path / "soakme.toml"
    p.write_text(SCENARIO)
    result = soak.run_soak(
        load_scenario(p),
        20.0 / 60.0,
        warmup_cycles=2,
        controller_factory=HoldFactory(),
    )
    assert result.cycles == 10
    assert result.simulated_s == pytest.approx(20.0, abs=0.05)
    assert result.statuses == ["ok"] * 10
    assert len(result.rss_mb) == 10 and min(result.rss_mb) > 10.0  # a real RSS, MB
    ref = result.rss_mb[1]
    assert result.memory_growth == pytest.approx((result.rss_mb[-1] - ref) / ref)
    assert result.memory_growth < 0.05


def test_soak_flags_are_checked(capsys, tmp_path):
    assert main(["soak", "--minutes", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--minutes" in err and "positive number" in err and "Traceback" not in err
    assert main(["soak", "--warmup", "0", "--json", str(tmp_path / "s.json")]) == 2
    assert "--warmup" in capsys.readouterr().err
    assert not (tmp_path / "s.json").exists()


def test_rss_is_the_resident_size():
    before = soak.rss_bytes()
    block = bytearray(50_000_000)
    block[::4096] = b"x" * len(block[::4096])  # touch every page
    assert soak.rss_bytes() - before > 40_000_000
    del block
