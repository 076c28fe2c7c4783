"""Good / Medium / Poor labels from numbers, the way the thesis's Tables 4.1 and 4.2 rate methods.

The thesis ("A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and
3D", ch. 4) compares its methods with each other on a three-step scale. Here a
label is derived from a score by a stated rule, relative to the other rows of the
same table (same input mesh):

    t = (score - worst) / (best - worst)
    Good if t >= 2/3, Medium if 1/3 <= t < 2/3, Poor if t < 1/3

where best / worst are the best and worst finite scores of the table's rows. If
all rows score the same every row is Good; a row without a finite score is
labelled "n/a". The scores (see the report's "Definitions" section):

* Speed: smoothing seconds, lower is better, placed on a log scale (a method
  twice as slow as another is as far from it at 0.1 s as at 10 s);
* Quality: mean over elements of the smallest angle (triangles) or of the
  smallest dihedral angle (tets), higher is better;
* Grading: :func:`meshlab_smooth.study.grading.grading_metrics`'s ``score``,
  higher is better.
"""

from __future__ import annotations

import math

#: the labels, best first
LABELS = ("Good", "Medium", "Poor")
#: label of a row without a finite score
NO_LABEL = "n/a"
#: t at or above which a row is Good / Medium
GOOD_AT = 2.0 / 3.0
MEDIUM_AT = 1.0 / 3.0


def relative_labels(scores, higher_is_better: bool = True, log: bool = False) -> list[str]:
    """Label each score Good / Medium / Poor by its place between the worst and the best (module docstring).

    Parameters
    ----------
    scores : sequence of float
        One score per table row (NaN / inf / None: no label).
    higher_is_better : bool, default True
        False for scores such as seconds.
    log : bool, default False
        Place the scores on a log scale (for seconds, where ratios matter); scores <= 0 get no label.
    """
    vals = [float(s) if s is not None else math.nan for s in scores]
    if log:
        vals = [math.log(v) if v > 0 else math.nan for v in vals]
    finite = [v for v in vals if math.isfinite(v)]
    if not finite:
        return [NO_LABEL] * len(vals)
    best = max(finite) if higher_is_better else min(finite)
    worst = min(finite) if higher_is_better else max(finite)
    span = best - worst
    out = []
    for v in vals:
        if not math.isfinite(v):
            out.append(NO_LABEL)
            continue
        t = 1.0 if span == 0 else (v - worst) / span
        out.append(LABELS[0] if t >= GOOD_AT else LABELS[1] if t >= MEDIUM_AT else LABELS[2])
    return out
