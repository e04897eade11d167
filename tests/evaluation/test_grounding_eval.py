from hitlgrasp.evaluation.grounding_eval import (
    Outcome,
    choose_threshold,
    grounding_metrics,
    present_scores_by_style,
    rejection_bound,
    rejects_too_many,
)


def phrasing(style: str, scores: list[float]) -> list[Outcome]:
    return [Outcome(True, s, True, style) for s in scores]


def test_metrics_count_a_rejected_true_sentence_as_wrong():
    outcomes = phrasing("robot", [0.9, 0.2]) + [Outcome(False, 0.1, False, "absent")]
    m = grounding_metrics(outcomes, 0.5)
    assert m["acc@0.5"] == 50.0
    assert m["rejected_present"] == 50.0
    assert m["rejected_absent"] == 100.0


def test_the_five_percent_rule_holds_for_each_phrasing_not_only_on_average():
    # robot sentences are sure of themselves; of 20 human ones, two score 0.35: a threshold of 0.4 rejects
    # 10% of the human phrasing, though only 5% of all true sentences
    robot = phrasing("robot", [0.99] * 20)
    human = phrasing("human", [0.35, 0.35] + [0.99] * 18)
    absent = [Outcome(False, 0.38, False, "absent") for _ in range(10)]
    outcomes = robot + human + absent
    assert grounding_metrics(outcomes, 0.4)["rejected_present"] == 5.0
    assert rejects_too_many(present_scores_by_style(outcomes), 0.4)
    assert not rejects_too_many(present_scores_by_style(outcomes), 0.3)
    assert choose_threshold(outcomes, z=0) < 0.36
    pooled = [Outcome(o.present, o.score, o.box_correct) for o in outcomes]  # one phrasing: 5% is allowed
    assert choose_threshold(pooled, z=0) >= 0.38


def test_a_threshold_chosen_on_few_sentences_keeps_further_below_the_limit():
    # 2 of 40 true sentences below 0.35 (5%): allowed as the plain limit, not with the safety margin
    outcomes = phrasing("robot", [0.35, 0.35] + [0.99] * 38) + [Outcome(False, 0.38, False, "absent")] * 10
    assert choose_threshold(outcomes, z=0) >= 0.38
    assert choose_threshold(outcomes) <= 0.35
    few, many = (present_scores_by_style(phrasing("robot", [0.1] * n + [0.9] * (19 * n)))[0] for n in (2, 200))
    assert rejection_bound(few, 0.5, 0) == rejection_bound(many, 0.5, 0) == 5.0
    assert 5.0 < rejection_bound(many, 0.5, 1.645) < rejection_bound(few, 0.5, 1.645)


def test_sentences_of_one_image_rejected_together_count_as_one_draw():
    # 100 images of 10 sentences; 5 images lose all their sentences, or 50 images lose one each
    def outcomes(lost: set[tuple[int, int]]) -> list[Outcome]:
        return [Outcome(True, 0.1 if (i, k) in lost else 0.9, True, "robot", i) for i in range(100) for k in range(10)]

    together = present_scores_by_style(outcomes({(i, k) for i in range(5) for k in range(10)}))[0]
    spread = present_scores_by_style(outcomes({(i, 0) for i in range(50)}))[0]
    assert rejection_bound(together, 0.5, 0) == rejection_bound(spread, 0.5, 0) == 5.0
    assert rejection_bound(together, 0.5, 1.645) > rejection_bound(spread, 0.5, 1.645) + 1.0


def test_a_threshold_that_rejects_nothing_is_always_allowed():
    outcomes = phrasing("robot", [0.05, 0.06, 0.07])
    assert choose_threshold(outcomes) <= 0.05
