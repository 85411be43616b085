from balance_sim.commands import bench


def _figures(**extra):
    qp = {
        "variables": 12,
        "inequality_rows": 24,
        "ours_build_solve_us": 30.0,
        "ours_build_us": 10.0,
        "ours_solve_us": 20.0,
        "alternatives_solve_us": {"daqp": 13.0},
        "ratio_vs_best_alternative": 2.3,
    }
    return {"qp": {"two_feet": qp}, "qp_ratio_vs_best_alternative": 2.3, **extra}


def test_core_table_prints_brackets_and_missing_figures_as_text(capsys):
    bench._print_table(
        _figures(
            pypoman_us_median=None,
            pypoman="not installed: pip install -e '.[bench]' (after apt-get install x)",
        )
    )
    out = capsys.readouterr().out
    assert "pypoman_us_median = not measured" in out
    assert "pip install -e '.[bench]'" in out
