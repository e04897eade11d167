import json
from pathlib import Path

import pytest
import torch

from hitlgrasp.config import ConfigError
from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.engine.checkpoint import save_checkpoint
from hitlgrasp.models.grounding.config import RegionChoiceConfig
from hitlgrasp.models.grounding.model import GroundingModel
from hitlgrasp.models.grounding.region_choice import (
    Evidence,
    RegionTable,
    SentenceReading,
    choose_weights,
    found_score,
    region_scores,
    relation_fits,
    voted_with_own,
)
from hitlgrasp.models.region_detector.model import Regions
from hitlgrasp.structures.scene import CLASSES
from tiny import tiny_grounding

BOX, CUP, PEN = CLASSES.index("box"), CLASSES.index("cup"), CLASSES.index("pen")
VOCABULARY = ("<pad>", "<unk>", "cup", "on", "box")


def one_hot(index: int, size: int = len(CLASSES)) -> torch.Tensor:
    row = torch.zeros(size)
    row[index] = 1.0
    return row


def test_a_box_offered_as_several_classes_is_one_row_with_each_class_score():
    boxes = torch.tensor([[10.0, 10, 30, 30], [10, 10, 30, 30], [50, 50, 70, 80]])
    regions = Regions(boxes, torch.tensor([BOX, CUP, PEN]), torch.tensor([0.6, 0.3, 0.9]), torch.zeros(3, 4))
    table = RegionTable.from_regions(regions, 2.0, 0.5)
    assert len(table.boxes) == 2
    first = int((table.boxes[:, 0] == 20).nonzero())
    assert table.boxes[first].tolist() == [20.0, 5.0, 60.0, 15.0]
    assert table.classes[first, BOX] == pytest.approx(0.6) and table.classes[first, CUP] == pytest.approx(0.3)
    assert table.classes[1 - first, PEN] == pytest.approx(0.9) and table.classes[1 - first].sum() == pytest.approx(0.9)
    empty = RegionTable.from_regions(Regions(torch.zeros(0, 4), torch.zeros(0, dtype=torch.long), torch.zeros(0),
                                             torch.zeros(0, 4)))
    assert empty.boxes.shape == (0, 4) and empty.classes.shape == (0, len(CLASSES))


def test_every_class_rows_hold_the_detectors_score_of_each_box_for_each_class():
    boxes = torch.tensor([[10.0, 10, 30, 30], [10, 10, 30, 30], [50, 50, 70, 80]])
    every = torch.full((3, len(CLASSES)), 0.01)
    every[:2, BOX], every[:2, CUP], every[:2, PEN] = 0.6, 0.3, 0.2  # the first box, offered as box and cup
    every[2, PEN] = 0.9
    regions = Regions(boxes, torch.tensor([BOX, CUP, PEN]), torch.tensor([0.6, 0.3, 0.9]), torch.zeros(3, 4), every)
    plain, full = RegionTable.from_regions(regions), RegionTable.from_regions(regions, every_class=True)
    first = int((full.boxes[:, 0] == 10).nonzero())
    assert plain.classes[first, PEN] == 0 and full.classes[first, PEN] == pytest.approx(0.2)
    assert full.classes[first, BOX] == pytest.approx(0.6) and full.classes[1 - first, CUP] == pytest.approx(0.01)
    assert torch.equal(RegionTable.from_regions(Regions(*list(vars(regions).values())[:4]), every_class=True).classes,
                       plain.classes)  # a detector without class scores: the classes it offered


def test_relations_read_left_and_right_by_centres_and_on_under_by_overlap():
    boxes = torch.tensor([[0.0, 0, 10, 10], [5, 5, 20, 20], [40, 0, 50, 10], [0, 0, 10, 10.5]])
    fits = relation_fits(boxes)
    on, under, left, right = (RELATIONS.index(r) for r in ("on", "under", "left", "right"))
    assert fits[0, 1, on] == 1 and fits[0, 1, under] == 1 and fits[0, 2, on] == 0
    assert fits[0, 2, left] == 1 and fits[0, 2, right] == 0 and fits[2, 0, right] == 1
    assert fits[0, 3].sum() == 0  # nearly the same box: one object, not a pair


def test_region_scores_gather_the_models_mass_and_the_sentences_classes():
    table = RegionTable(torch.tensor([[0.0, 0, 10, 10], [40, 0, 50, 10]]), torch.stack([one_hot(BOX), one_hot(CUP)]))
    anchor_boxes = torch.tensor([[[0.0, 0, 10, 10], [1, 0, 10, 10], [40, 0, 50, 10]]])
    probs = torch.tensor([[0.5, 0.2, 0.1]])
    reading = SentenceReading(one_hot(CUP)[None], one_hot(BOX)[None], one_hot(RELATIONS.index("right"), 4)[None])
    scores = region_scores(probs, anchor_boxes, reading, table)
    assert scores.mass[0].tolist() == pytest.approx([0.7, 0.1])
    assert scores.subject[0].tolist() == [0.0, 1.0]
    assert scores.pair[0].tolist() == [0.0, 1.0]  # the cup is right of the box; the box is not right of a cup
    assert int(scores.combined(0.0, 0.0).argmax()) == 0 and int(scores.combined(0.5, 0.2).argmax()) == 1
    found = found_score(torch.tensor([0.2]), scores, 0.5)
    assert float(found) == pytest.approx((0.8 ** 0.5) * 1.0)


class FixedReading(torch.nn.Module):
    """Stands in for the sentence head: every sentence names ``subject``."""

    def __init__(self, subject: int):
        super().__init__()
        self.subject = subject

    def forward(self, vectors: torch.Tensor) -> SentenceReading:
        n = len(vectors)
        return SentenceReading(one_hot(self.subject).expand(n, -1), one_hot(BOX).expand(n, -1),
                               torch.full((n, len(RELATIONS)), 0.25))


def choosing_model(subject: int, own_box_weight: float = 0.0) -> GroundingModel:
    choice = RegionChoiceConfig(subject_weight=0.9, pair_weight=0.0, found_weight=0.0, min_mass=0.0,
                                own_box_weight=own_box_weight)
    torch.manual_seed(0)
    model = GroundingModel(tiny_grounding(model={"vocabulary": VOCABULARY, "region_choice": choice}).model).eval()
    model.sentence_parts = FixedReading(subject)
    return model


def test_with_regions_the_box_is_the_region_of_the_class_the_sentence_names():
    model = choosing_model(CUP)
    image = torch.rand(1, 3, 72, 96)
    table = RegionTable(torch.tensor([[2.0, 2, 30, 30], [50, 20, 90, 60]]), torch.stack([one_hot(BOX), one_hot(CUP)]))
    own = model.ground(image, ["cup on box"])[0]
    chosen = model.ground(image, ["cup on box"], regions=[table])[0]
    assert chosen.box == (50.0, 20.0, 90.0, 60.0)
    assert chosen.score == pytest.approx(own.score)  # found weight 0: the model's own "found" score
    model.sentence_parts = FixedReading(BOX)
    assert model.ground(image, ["cup on box"], regions=[table])[0].box == (2.0, 2.0, 30.0, 30.0)
    no_regions = RegionTable(torch.zeros(0, 4), torch.zeros(0, len(CLASSES)))
    assert model.ground(image, ["cup on box"], regions=[no_regions])[0].box == own.box


def test_a_chosen_region_is_moved_towards_the_models_own_box_only_where_the_two_agree():
    chosen = torch.tensor([[10.0, 10, 50, 50], [10, 10, 50, 50]])
    own = torch.tensor([[20.0, 10, 60, 50], [70, 70, 90, 90]])  # IoU 0.6 with its region; the second: none
    voted = voted_with_own(chosen, own, 0.25, 0.3)
    assert voted[0].tolist() == [12.5, 10.0, 52.5, 50.0]
    assert voted[1].tolist() == chosen[1].tolist()
    assert voted_with_own(chosen, own, 0.25, 0.7).tolist() == chosen.tolist()  # IoU 0.6 is under 0.7
    assert voted_with_own(chosen, own, 0.0, 0.3) is chosen


def test_with_box_voting_the_box_said_lies_between_the_region_and_the_models_own_box():
    model = choosing_model(CUP)
    image = torch.rand(1, 3, 72, 96)
    own = model.ground(image, ["cup on box"])[0].box
    region = torch.tensor(own) + torch.tensor([4.0, 0, 4, 0])  # the same object, a little to the right
    table = RegionTable(region[None], one_hot(CUP)[None])
    assert model.ground(image, ["cup on box"], regions=[table])[0].box == pytest.approx(tuple(region.tolist()))
    voted = choosing_model(CUP, own_box_weight=0.5).ground(image, ["cup on box"], regions=[table])[0].box
    assert voted == pytest.approx(tuple((region - torch.tensor([2.0, 0, 2, 0])).tolist()), abs=1e-4)


def evidence(subject_right: bool, present: bool = True) -> Evidence:
    """Two regions; the model's mass prefers the wrong one (0), the subject score the right one (1) when
    ``subject_right``. p(not in the scene) is the same for every sentence: only the regions tell an
    absent subject apart."""
    subject = torch.tensor([0.1, 0.9]) if subject_right else torch.tensor([0.5, 0.5])
    return Evidence(torch.tensor([0.6, 0.4]), subject if present else torch.tensor([0.02, 0.01]),
                    torch.tensor([0.5, 0.5]), torch.tensor([False, present]), False, 0.1, present)


def test_the_weights_are_the_ones_that_ground_val_right_and_reject_absent_objects():
    items = [evidence(True) for _ in range(20)] + [evidence(False, present=False) for _ in range(5)]
    chosen = choose_weights(items, 1e-3)
    assert chosen["subject_weight"] > 0 and chosen["acc@0.5"] == 100.0
    assert chosen["found_weight"] > 0 and chosen["rejected_absent"] == 100.0
    items = [evidence(False) for _ in range(20)]
    assert choose_weights(items, 1e-3)["subject_weight"] == 0.0  # no help: the smallest weight


def saved_grounding(tmp_path: Path, regions: bool = False) -> Path:
    config = tiny_grounding(model={"vocabulary": VOCABULARY, **({"region_choice": {}} if regions else {})})
    torch.manual_seed(0)
    model = GroundingModel(config.model)
    save_checkpoint(tmp_path / "grounding", model, {"task": "grounding", "config": config.to_json()})
    return tmp_path / "grounding"


def test_the_region_choice_stage_needs_a_trained_grounding_model_and_a_readable_detector(tmp_path: Path):
    from hitlgrasp.models.grounding.registration import region_choice_config

    stage = {"stage": "region_choice"}
    with pytest.raises(ConfigError, match="train.grounding_from"):
        region_choice_config(tiny_grounding(train=stage))
    with pytest.raises(ConfigError, match="train.grounding_from"):
        region_choice_config(tiny_grounding(train={**stage, "grounding_from": str(tmp_path / "nothing")}))
    source = saved_grounding(tmp_path)
    missing = {"region_choice": {"detector": str(tmp_path / "no_detector")}}
    with pytest.raises(ConfigError, match="model.region_choice.detector"):
        region_choice_config(tiny_grounding(model=missing, train={**stage, "grounding_from": str(source)}))


@pytest.mark.parametrize("reader", ["sentence", "words"])
def test_the_region_choice_stage_trains_only_the_sentence_head_and_chooses_weights_on_val(tmp_path: Path, reader: str):
    from click.testing import CliRunner

    from hitlgrasp.cli import main
    from hitlgrasp.registry import load
    from tiny import SAMPLE_SIM, TINY_REGION_DETECTOR, cli_train

    detector_run = tmp_path / "detector"
    assert cli_train("detector", TINY_REGION_DETECTOR, detector_run, tmp_path).exit_code == 0
    source = saved_grounding(tmp_path)
    config = tmp_path / "stage.json"
    config.write_text(json.dumps({
        "model": {"region_choice": {"detector": str(detector_run / "best"), "hidden": 8, "reader": reader,
                                    "reader_dim": 8}},
        "train": {"stage": "region_choice", "grounding_from": str(source), "epochs": 1, "batch_size": 2,
                  "limit_batches": 2, "validation_images": 2, "warmup_steps": 1, "paraphrase_share": 0.5}}))
    out = tmp_path / "choice"
    result = CliRunner().invoke(main, ["train", "grounding", "--data", str(SAMPLE_SIM), "--config", str(config),
                                       "--out", str(out)])
    assert result.exit_code == 0, result.output
    trained = load(out / "best")
    before = load(source)
    choice = trained.config.model.region_choice
    assert choice is not None and len(choice.detector_sha256) == 64 and 0 <= choice.threshold <= 1
    assert choice.reader == reader
    for name, value in before.model.state_dict().items():  # everything but the new head is the source's
        assert torch.equal(trained.model.state_dict()[name], value), name
    evaluated = CliRunner().invoke(main, ["eval", "grounding", "--data", str(SAMPLE_SIM), "--split", "all",
                                          "--checkpoint", str(out / "best"), "--json", str(tmp_path / "m.json")])
    assert evaluated.exit_code == 0, evaluated.output
    report = json.loads((tmp_path / "m.json").read_text())
    assert report["regions"] is True and report["threshold"] == choice.threshold
    own = CliRunner().invoke(main, ["eval", "grounding", "--data", str(SAMPLE_SIM), "--split", "all", "--no-regions",
                                    "--checkpoint", str(out / "best"), "--json", str(tmp_path / "own.json")])
    assert own.exit_code == 0, own.output
    assert json.loads((tmp_path / "own.json").read_text())["threshold"] == trained.config.eval.threshold
    image = str(SAMPLE_SIM / "JPEGImages" / "00001.jpg")
    for extra in ([], ["--no-regions"]):
        grounded = CliRunner().invoke(main, ["ground", image, "the cans on the paper", "--checkpoint",
                                             str(out / "best"), "--json", *extra])
        assert grounded.exit_code == 0, grounded.output
        assert json.loads(grounded.output)["found"] in (True, False)


def test_a_mirrored_scenes_descriptions_swap_left_and_right_in_their_relation_too():
    from hitlgrasp.data.grounding_dataset import grounding_sample
    from hitlgrasp.data.records import SceneRecords
    from tiny import SAMPLE_SIM

    for record in SceneRecords(SAMPLE_SIM):
        plain, mirrored = grounding_sample(record, 96, 72), grounding_sample(record, 96, 72, flip=True)
        for a, b in zip(plain.queries, mirrored.queries):
            assert (a.subject, a.object) == (b.subject, b.object) and a.relation in RELATIONS
            swapped = {"left": "right", "right": "left"}.get(a.relation, a.relation)
            assert b.relation == swapped
        if any(q.relation in ("left", "right") for q in plain.queries):
            return
    pytest.fail("no sample scene says left or right")
