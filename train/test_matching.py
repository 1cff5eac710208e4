"""The imitation baseline's Hungarian matching against a hand-made case (pytest)."""

import numpy as np

from matching import loss_targets, match, pair_costs


def test_each_plan_is_paired_once_with_least_total_cost():
    # Two plans, at 0 and 10 (1-D). Predictions at 1, 2 and 9: the nearest plan of both 1 and 2
    # is 0, but only one of them may have it; pairing 1->0, 9->10 costs 1 + 1 = 2, the least.
    # A nearest-plan (greedy) pairing would give 1->0, 2->0, 9->10.
    pred = np.array([[2.0], [1.0], [9.0]])
    plans = np.array([[0.0], [10.0]])
    cost = pair_costs(pred, plans)
    np.testing.assert_allclose(cost, [[4, 64], [1, 81], [81, 1]])
    rows, cols = match(cost)
    assert list(zip(rows.tolist(), cols.tolist())) == [(1, 0), (2, 1)]
    # The unpaired prediction (at 2) is told the cost to its nearest plan.
    np.testing.assert_allclose(loss_targets(cost, rows, cols), [4, 1, 1])


def test_more_plans_than_predictions_pairs_every_prediction():
    # 2 predictions, 3 plans, both predictions nearest to plan 0: the pairs must be distinct
    # plans and as cheap in total as the best of all 6 pairings (brute force).
    pred = np.array([[0.0, 0.0], [1.0, 0.0]])
    plans = np.array([[0.5, 0.0], [3.0, 3.0], [-2.0, 0.5]])
    cost = pair_costs(pred, plans)
    rows, cols = match(cost)
    total = cost[rows, cols].sum()
    best = min(cost[0, a] + cost[1, b] for a in range(3) for b in range(3) if a != b)
    assert len(rows) == 2 and len(set(cols.tolist())) == 2
    assert np.isclose(total, best)
    np.testing.assert_allclose(loss_targets(cost, rows, cols), cost[rows, cols])
