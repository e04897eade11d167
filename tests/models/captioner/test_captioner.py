import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from hitlgrasp.cli import main
from hitlgrasp.data.records import SceneRecords
from hitlgrasp.data.transforms import flip_boxes
from hitlgrasp.evaluation.caption_eval import caption_metrics, graspable_right, judge
from hitlgrasp.language.checker import check_description
from hitlgrasp.models.captioner.config import CaptionerConfig
from hitlgrasp.models.captioner.model import Captioner, caption_vocabulary, pad_regions
from hitlgrasp.models.captioner.reward import CorpusCiderD, subject_is_free, weighted_rewards
from hitlgrasp.models.captioner.samples import caption_samples, grasp_targets
from hitlgrasp.models.half_weights import available as half_weights_available
from hitlgrasp.models.region_detector.cache import load_detector
from tiny import SAMPLE_SIM, cli_train

TINY = {"d_model": 32, "layers": 2, "heads": 2, "memory_slots": 4, "feedforward": 64, "max_words": 8,
        "dropout": 0.0}
SENTENCES = ["apple on notebook", "tape left of mobile phone", "cup under box"]


def tiny_captioner(**overrides) -> Captioner:
    torch.manual_seed(0)
    values = {**TINY, "vocabulary": list(caption_vocabulary(SENTENCES)), "input_dim": 12, **overrides}
    return Captioner(CaptionerConfig.model_validate_json(json.dumps(values)))


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HITLGRASP_CACHE", str(tmp_path / "cache"))


def test_padding_regions_change_nothing_and_every_encoder_layer_is_kept():
    model = tiny_captioner().eval()
    regions = torch.randn(1, 3, 12)
    alone, padding = pad_regions([regions[0]])
    padded, padded_mask = pad_regions([regions[0], torch.randn(5, 12)])
    a, b = model.encode(alone, padding), model.encode(padded, padded_mask)
    assert len(a) == 2
    assert torch.allclose(a[-1][0], b[-1][0, :3], atol=1e-5)


def test_geometry_attention_ignores_padding_and_reads_how_the_boxes_lie():
    model = tiny_captioner(geometry_attention=True, class_features=False).eval()
    regions = torch.rand(3, 12)
    alone, padding = pad_regions([regions])
    padded, padded_mask = pad_regions([regions, torch.rand(5, 12)])
    a, b = model.encode(alone, padding), model.encode(padded, padded_mask)
    assert torch.allclose(a[-1][0], b[-1][0, :3], atol=1e-5)
    boxes = model.boxes
    assert (boxes.start, boxes.stop) == (5, 9)  # 12 values: 5 of features, then the box
    with torch.no_grad():
        model.geometry.per_layer[0].bias.zero_()
        model.geometry.per_layer[0].weight.zero_()
        flat = model.encode(alone, padding)[0]
    assert not torch.allclose(a[0], flat, atol=1e-4)


def test_decoding_with_projected_memory_and_step_by_step_gives_the_same_logits():
    model = tiny_captioner().eval()
    model.use_half_weights(False)
    regions, padding = pad_regions([torch.randn(4, 12), torch.randn(2, 12)])
    encoded = model.encode(regions, padding)
    tokens = torch.tensor([[2, 5, 6], [2, 7, 0]])
    with torch.no_grad():
        plain = model.logits(tokens, encoded, padding)
        memory = model.project_memory(encoded)
        fast = model.logits(tokens, encoded, padding, memory)
        caches, steps = [None] * len(model.decoder), []
        for position in range(tokens.shape[1]):
            logits, caches = model.step_logits(tokens[:, position], position, caches, encoded, padding, memory)
            steps.append(logits)
    assert torch.allclose(plain, fast, atol=1e-5)
    assert torch.allclose(plain[0], torch.stack(steps, 1)[0], atol=1e-5)  # row 1 pads its last word


def _steps(model: Captioner, tokens: torch.Tensor, regions: torch.Tensor, padding: torch.Tensor) -> torch.Tensor:
    """(B, T, vocabulary) logits of ``tokens`` decoded step by step as beam search decodes them."""
    encoded = model.encode(regions, padding)
    memory, half = model.project_memory(encoded), model.half_decoder()
    caches, steps = [None] * len(model.decoder), []
    for position in range(tokens.shape[1]):
        logits, caches = model.step_logits(tokens[:, position], position, caches, encoded, padding, memory, half)
        steps.append(logits)
    return torch.stack(steps, 1)


@pytest.mark.skipif(not half_weights_available(), reason="no fbgemm half-precision product here")
def test_half_precision_steps_give_the_full_precision_logits_up_to_rounding_and_follow_new_weights():
    model = tiny_captioner(layers=3).eval()
    regions, padding = pad_regions([torch.randn(4, 12), torch.randn(2, 12)])
    tokens = torch.tensor([[2, 5, 6, 7], [2, 7, 8, 5]])
    with torch.no_grad():
        model.use_half_weights(False)
        assert model.half_decoder() is None
        full = _steps(model, tokens, regions, padding)
        model.use_half_weights(True)
        half = _steps(model, tokens, regions, padding)
        assert model.half_decoder() is model.half_decoder()  # packed once while the weights stay
        assert (half - full).abs().max() <= 2e-3 * full.abs().max()
        model.out.bias.add_(1.0)  # a changed weight is packed again
        assert torch.allclose(_steps(model, tokens, regions, padding), half + 1.0, atol=2e-3 * full.abs().max())
        model.train()
        assert model.half_decoder() is None  # training decodes with the weights themselves
        model.eval().double()
        assert model.half_decoder() is None  # fbgemm multiplies 32-bit floats only


def test_learns_one_sentence_and_beam_search_says_it_with_a_high_probability():
    model = tiny_captioner()
    regions, padding = pad_regions([torch.randn(4, 12), torch.randn(2, 12)])
    targets = [model.token_ids(SENTENCES[0]), model.token_ids(SENTENCES[1])]
    optimiser = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(150):
        loss = model.teacher_forced_loss(model.encode(regions, padding), padding, targets, torch.tensor([0, 1]))
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    model.eval()
    captions = model.beam_search(model.encode(regions, padding), padding)
    assert [c.text for c in captions] == SENTENCES[:2]
    assert all(0.5 < c.score <= 1.0 for c in captions)
    greedy = model.beam_search(model.encode(regions, padding), padding, beam_size=1)
    assert [c.text for c in greedy] == SENTENCES[:2]
    beams = model.beam_candidates(model.encode(regions, padding), padding, beam_size=3)
    assert [b[0].text for b in beams] == SENTENCES[:2] and all(len(b) == 3 for b in beams)
    assert all(b[0].log_probability >= b[1].log_probability >= b[2].log_probability for b in beams)


def test_sampled_sentences_carry_a_log_probability_with_gradient():
    model = tiny_captioner()
    regions, padding = pad_regions([torch.randn(4, 12)])
    encoded = model.encode(regions, padding)
    ids = model.sample(encoded, padding, 3, torch.Generator().manual_seed(0))
    assert len(ids) == 3 and all(0 < len(row) <= 9 for row in ids)
    taken, real = model.sequence_log_probabilities(encoded, padding, ids, torch.zeros(3, dtype=torch.long))
    log_probability = taken.sum(1)
    assert log_probability.shape == (3,) and (log_probability <= 0).all() and real.sum() == sum(map(len, ids))
    log_probability.sum().backward()
    assert model.out.weight.grad.abs().sum() > 0


def test_cider_d_prefers_the_reference_and_subject_weights_follow_the_mode():
    corpus = [["apple on notebook", "apple sitting on notebook"], ["cup under box"], ["tape left of mobile phone"]]
    cider = CorpusCiderD(corpus)
    scores = cider.scores(["apple on notebook", "cup left of apple"], [corpus[0], corpus[0]])
    assert scores[0] > scores[1] >= 0
    free = np.array([1.0, 0.0])
    assert np.allclose(weighted_rewards(scores, free, "none"), scores)
    assert np.allclose(weighted_rewards(scores, free, "batch"), scores * 0.5)
    assert np.allclose(weighted_rewards(scores, free, "sentence"), [scores[0], 0.0])
    assert np.allclose(weighted_rewards(scores, free, "checked", np.array([0.0, 1.0])), [0.0, scores[1]])


def test_the_scene_judges_explanations():
    record = SceneRecords(SAMPLE_SIM, "train")[0]
    graph = record.lvmrd.graph
    right = grasp_targets(record)[0]
    wrong = next(d.text for d in record.descriptions("robot") if not d.grasp)
    assert judge(right, record) == (True, True) and subject_is_free(right, record.scene, graph)
    assert judge(wrong, record)[0] is False
    assert judge("banana banana", record) == (False, False)
    others = [r for r in SceneRecords(SAMPLE_SIM, "train") if grasp_targets(r)][1:4]
    triples = [(record, wrong, grasp_targets(record))] + [(r, grasp_targets(r)[0], grasp_targets(r)) for r in others]
    metrics = caption_metrics(triples)
    assert metrics["accuracy"] == 75.0 and metrics["n"] == 4 and metrics["CIDEr-D"] > 0


def test_a_right_explanation_about_an_object_without_labelled_grasps_is_not_graspable():
    record = next(r for r in SceneRecords(SAMPLE_SIM, "train") if r.free_objects_with_grasps() and grasp_targets(r))
    right = next(t for t in grasp_targets(record) if graspable_right(t, record))
    subjects = set(check_description(right, record.scene, record.lvmrd.graph).subject_indices)
    # the same scene with no grasp labelled on any object the sentence holds for
    ungraspable = dataclasses.replace(record, scene=dataclasses.replace(
        record.scene, grasps=[g for g in record.scene.grasps if g.object_index not in subjects]))
    assert judge(right, ungraspable)[0] is True
    assert graspable_right(right, ungraspable) is False
    assert graspable_right("banana banana", record) is False


def share_with_partner(boxes: torch.Tensor, others: torch.Tensor, tolerance: float = 0.08) -> float:
    """The share of ``boxes`` that have a box of ``others`` within ``tolerance`` in every coordinate."""
    gap = (boxes[:, None, :] - others[None, :, :]).abs().amax(2).amin(1)
    return float((gap <= tolerance).float().mean())


def test_mirrored_samples_read_the_mirrored_regions_and_swap_left_and_right(tmp_path: Path):
    detector, sha = load_detector("weights/region_detector")
    plain = caption_samples(SAMPLE_SIM, "train", detector, sha, True, limit=2, progress=False)
    mirrored = caption_samples(SAMPLE_SIM, "train", detector, sha, True, limit=2, progress=False, mirrored=True)
    assert len(list((tmp_path / "cache" / "regions").glob("*.pt"))) == 2  # each has its own cache entry
    for a, b in zip(plain, mirrored):
        assert b.mirrored and not a.mirrored and b.record is not None and a.image_id == b.image_id
        assert [b.in_scene(t) for t in b.targets] == a.targets
        assert all(judge(b.in_scene(t), b.record) == (True, True) for t in b.targets)
        # the mirror's boxes (input columns 256-259, fractions of the image), flipped back, are the plain
        # image's boxes: most have a plain box within 0.08 of the image in every coordinate, unflipped few
        assert share_with_partner(flip_boxes(b.regions[:, 256:260], 1.0), a.regions[:, 256:260]) >= 0.75
        assert share_with_partner(b.regions[:, 256:260], a.regions[:, 256:260]) <= 0.25
    assert any("left" in t or "right" in t for s in mirrored for t in s.targets)


def test_train_xe_then_scst_evaluate_and_explain_from_the_command_line(tmp_path: Path):
    xe = tmp_path / "xe"
    result = cli_train("captioner", TINY, xe, tmp_path, "--set", "train.flip=true")
    assert result.exit_code == 0, result.output
    runner = CliRunner()
    scst = tmp_path / "scst"
    result = cli_train("captioner", TINY, scst, tmp_path, "--set", 'train.phase="scst"',
                       "--set", f'train.init_from="{xe / "best"}"')
    assert result.exit_code == 0, result.output
    info = json.loads((scst / "best.json").read_text())
    assert info["config"]["train"]["phase"] == "scst"
    assert info["config"]["model"]["vocabulary"] == json.loads((xe / "best.json").read_text())["config"]["model"][
        "vocabulary"]
    metrics, predictions = tmp_path / "m.json", tmp_path / "p.jsonl"
    result = runner.invoke(main, ["eval", "captioner", "--data", str(SAMPLE_SIM), "--checkpoint", str(scst),
                                  "--json", str(metrics), "--predictions", str(predictions)])
    assert result.exit_code == 0, result.output
    assert {"accuracy", "subject_accuracy", "CIDEr-D"} <= set(json.loads(metrics.read_text()))
    top = tmp_path / "top.json"
    result = runner.invoke(main, ["eval", "captioner", "--data", str(SAMPLE_SIM), "--checkpoint", str(scst),
                                  "--top-beam", "--json", str(top)])
    assert result.exit_code == 0, result.output
    assert set(json.loads(top.read_text())) == set(json.loads(metrics.read_text()))
    lines = [json.loads(line) for line in predictions.read_text().splitlines()]
    assert len(lines) == 2 and set(lines[0]) == {"image_id", "text", "score"}
    image = SAMPLE_SIM / "JPEGImages" / f"{lines[0]['image_id']}.jpg"
    result = runner.invoke(main, ["explain", str(image), "--checkpoint", str(scst), "--json"])
    assert result.exit_code == 0, result.output
    assert set(json.loads(result.output.splitlines()[-1])) == {"text", "score", "log_probability"}
    broken = tmp_path / "broken.jpg"
    broken.write_bytes(b"not an image")
    result = runner.invoke(main, ["explain", str(broken), "--checkpoint", str(scst)])
    assert result.exit_code == 1 and "Traceback" not in result.output


def test_scst_must_start_from_a_captioner(tmp_path: Path):
    result = CliRunner().invoke(main, ["train", "captioner", "--data", str(SAMPLE_SIM), "--set",
                                       'train.phase="scst"', "--set", 'train.init_from="weights/region_detector"',
                                       "--out", str(tmp_path / "run")])
    assert result.exit_code == 1 and "not a captioner" in result.output
