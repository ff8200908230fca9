"""Identities from posteriors: each id at most once, and a confidence that counts the
frame's other balls (max-marginals of the assignment)."""

from __future__ import annotations

import numpy as np
import pytest

from perception.identify import Palette, assign, colour_loglik, posteriors


def rows(*dicts: dict[int, float]) -> np.ndarray:
    post = np.full((len(dicts), 16), 1e-9)
    for r, d in enumerate(dicts):
        for b, p in d.items():
            post[r, b] = p
    return post / post.sum(axis=1, keepdims=True)


def test_a_ball_between_two_ids_is_certain_when_the_other_id_is_seen_elsewhere():
    ids, conf = assign(rows({2: 0.6, 4: 0.4}, {4: 0.999, 2: 0.001}))
    assert ids.tolist() == [2, 4]
    assert conf[0] > 0.99 and conf[1] > 0.99


def test_a_ball_between_two_ids_stays_uncertain_alone():
    ids, conf = assign(rows({2: 0.6, 4: 0.4}))
    assert ids.tolist() == [2]
    assert conf[0] == pytest.approx(0.6, abs=1e-6)


def test_two_balls_that_both_look_like_the_cue_ball_are_both_uncertain():
    ids, conf = assign(rows({0: 0.99, 9: 0.01}, {0: 0.99, 9: 0.005, 13: 0.005}))
    assert 0 in ids.tolist()
    assert conf.max() < 0.9


def test_ids_are_used_at_most_once_and_a_ball_without_evidence_gets_none():
    post = rows({1: 1.0}, {1: 0.9, 9: 0.1}, {1: 0.8, 3: 0.2})
    post = np.vstack([post, np.zeros(16)])
    ids, conf = assign(post)
    named = ids[ids >= 0]
    assert len(set(named.tolist())) == len(named) == 3
    assert ids[3] == -1 and conf[3] == 0.0


def test_posteriors_of_no_evidence_are_zero_and_others_sum_to_one():
    ll = np.vstack([np.full(16, -np.inf), np.linspace(-5, 0, 16)])
    post = posteriors(ll)
    assert post[0].sum() == 0.0
    assert post[1].sum() == pytest.approx(1.0) and int(np.argmax(post[1])) == 15


def test_the_standard_colours_are_told_apart_maroon_from_red_by_the_least():
    """Maroon is red in a third of the light: only the light's prior tells them apart."""
    cloth = np.array([0.017, 0.17, 0.10])  # a green cloth's linear RGB
    deep = Palette.standard(cloth, "deep")
    margins = {}
    for c in range(7):
        lab = deep.lab[c][np.argmax(deep.logprior)]  # each colour as most often seen
        ll = colour_loglik(lab, deep)
        assert int(np.argmax(ll)) == c
        margins[c + 1] = (np.sort(ll)[-1] - np.sort(ll)[-2], int(np.argsort(ll)[-2]) + 1)
    assert all(m > 4 for m, _ in margins.values())
    assert min(margins.items(), key=lambda kv: kv[1][0])[0] in (3, 7)
    with pytest.raises(KeyError):
        Palette.standard(cloth, "nowhere")
