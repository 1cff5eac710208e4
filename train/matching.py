"""Hungarian matching for the imitation baseline (train/imitation.py), numpy and scipy only.

Each of the K predicted trajectories is paired with a *unique* feasible trajectory of the
object's labels so that the summed cost of the pairs is least (scipy's linear_sum_assignment,
the Hungarian method): two predictions never chase the same plan, so the K outputs spread over
the object's different solutions instead of collapsing onto their mean. With fewer plans than
predictions, the unpaired predictions get no imitation loss; every prediction's loss head learns
the cost it would be charged: its pair's, or for an unpaired one the cost to its nearest plan.
"""

import numpy as np
from scipy.optimize import linear_sum_assignment


def pair_costs(pred, targets):
    """Mean squared difference of every prediction (K x D) with every target (M x D): K x M."""
    pred = np.asarray(pred, dtype=np.float64)
    targets = np.asarray(targets, dtype=np.float64)
    return ((pred[:, None, :] - targets[None, :, :]) ** 2).mean(axis=2)


def match(cost):
    """The pairs (prediction, target) of least total cost, each side used at most once, sorted
    by prediction: min(K, M) pairs."""
    rows, cols = linear_sum_assignment(np.asarray(cost))
    order = np.argsort(rows)
    return rows[order], cols[order]


def loss_targets(cost, rows, cols):
    """What each prediction's loss head should say: its pair's cost, or the cost to the nearest
    target for a prediction left unpaired."""
    out = np.asarray(cost).min(axis=1).copy()
    out[rows] = np.asarray(cost)[rows, cols]
    return out
