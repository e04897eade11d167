import pytest
import torch

from hitlgrasp.data.grounding_dataset import GroundingDataset
from hitlgrasp.models.grounding.model import GroundingModel, coordinate_map
from hitlgrasp.models.grounding.registration import training
from tiny import SAMPLE_SIM, tiny_grounding


def tiny_model(**overrides):
    config = tiny_grounding(model={"vocabulary": ("<pad>", "<unk>", "cup", "on", "box"), **overrides})
    torch.manual_seed(0)
    return GroundingModel(config.model)


def test_coordinate_map_spans_minus_one_to_one():
    grid = coordinate_map(3, 4, torch.device("cpu"))
    assert grid.shape == (8, 3, 4)
    assert grid[0, 0, 0] == -1 and grid[2, 0, 3] == 1 and grid[3, 2, 0] == 1
    assert torch.allclose(grid[6], torch.full((3, 4), 1 / 3)) and torch.allclose(grid[7], torch.full((3, 4), 1 / 4))


def test_the_positive_anchor_is_at_the_box_centre_with_the_best_shape():
    model = tiny_model()
    features = model.image_features(torch.rand(1, 3, 72, 96))
    grid = model._anchor_grid(features)
    box = torch.tensor([40.0, 20.0, 72.0, 52.0])  # 32 x 32 at (56, 36): the anchor (32, 32) at stride 32
    index, has_box, terms = model.targets(grid, [box, None])
    j, i, stride, aw, ah = grid[index[0]].tolist()
    assert (stride, aw, ah) == (32.0, 32.0, 32.0) and (j, i) == (1, 1)
    assert index[1] == len(grid) and has_box.tolist() == [True, False]
    decoded = model.decode(grid[index[:1]], torch.cat([torch.logit(terms[:1, :2]), terms[:1, 2:]], 1))
    assert torch.allclose(decoded[0], box, atol=1e-3)


def test_losses_are_finite_and_reach_every_trainable_part():
    model = tiny_model()
    losses = model(torch.rand(2, 3, 72, 96), torch.tensor([0, 0, 1]), ["cup on box", "box", "cup"],
                   [torch.tensor([10.0, 10.0, 40.0, 30.0]), None, torch.tensor([50.0, 30.0, 90.0, 70.0])])
    total = sum(losses.values())
    assert torch.isfinite(total) and set(losses) == {"loss_confidence", "loss_box"}
    total.backward()
    assert model.text_encoder.embed.weight.grad.abs().sum() > 0
    assert model.absent[0].weight.grad.abs().sum() > 0 and model.visual.stem[0].weight.grad.abs().sum() > 0


def test_image_features_are_reused_by_every_sentence():
    model = tiny_model().eval()
    image = torch.rand(1, 3, 72, 96)
    features = model.image_features(image)
    texts = ["cup on box", "box under cup"]
    together = model.ground_features(features, torch.zeros(2, dtype=torch.long), texts)
    alone = [model.ground(image, [t])[0] for t in texts]
    # batched and single sentences may take different float kernels: equal to rounding, not bit for bit
    assert [r.box for r in together] == [pytest.approx(r.box, abs=1e-3) for r in alone]
    assert all(0 <= r.box[0] <= r.box[2] <= 96 and 0 <= r.box[1] <= r.box[3] <= 72 for r in together)


def test_one_sentence_is_grounded_on_one_thread_as_the_batch_grounds_it(two_threads, monkeypatch):
    model = tiny_model().eval()
    features = model.image_features(torch.rand(1, 3, 72, 96))
    batched = model.ground_features(features, torch.zeros(2, dtype=torch.long), ["cup on box", "box"])
    threads = []
    own_answer = model.own_answer
    monkeypatch.setattr(model, "own_answer", lambda *a: threads.append(torch.get_num_threads()) or own_answer(*a))
    alone = model.ground_sentence(features, "cup on box")
    assert threads == [1] and torch.get_num_threads() == 2
    assert alone.box == pytest.approx(batched[0].box, abs=1e-3) and alone.found == batched[0].found


def test_training_builds_the_transformer_vocabulary_from_the_training_text():
    config = tiny_grounding()
    task, train_set = training(config, SAMPLE_SIM)
    vocabulary = task.config.model.vocabulary
    assert vocabulary[:2] == ("<pad>", "<unk>") and "on" in vocabulary and "parcel" not in vocabulary
    assert len(train_set) == 2 * len(GroundingDataset(SAMPLE_SIM, "train", 96, 72))


def test_mirrored_samples_swap_left_and_right():
    plain, mirrored = GroundingDataset(SAMPLE_SIM, None, 96, 72, flip=True)[0], None
    data = GroundingDataset(SAMPLE_SIM, None, 96, 72, flip=True)
    mirrored = data[len(data) // 2]
    for a, b in zip(plain.queries, mirrored.queries):
        assert (" left" in a.text) == (" right" in b.text) and a.subject == b.subject
    index = next(iter(plain.boxes))
    assert torch.allclose(mirrored.boxes[index][[2, 0]], 96 - plain.boxes[index][[0, 2]])


def test_the_pyramid_and_dense_class_loss_train_the_encoder_from_segmentation_maps():
    model = tiny_model(pyramid=16, blocks=(1, 2, 1, 1, 1), dense_class_head=True)
    maps = torch.zeros(2, 72, 96, dtype=torch.long)
    maps[0, 8:40, 8:40] = 5
    losses = model(torch.rand(2, 3, 72, 96), torch.tensor([0, 1]), ["cup", "box"], [None, None],
                   class_maps=maps, class_map_weight=1.0)
    assert torch.isfinite(losses["loss_dense_class"])
    losses["loss_dense_class"].backward()
    assert model.visual.body.stem[0].weight.grad.abs().sum() > 0 and model.visual.fpn is not None


def test_class_maps_follow_the_segmentation_and_the_mirror():
    data = GroundingDataset(SAMPLE_SIM, "train", 80, 60, flip=True, class_maps=True)
    data.check_class_maps()
    plain, mirrored = data[0], data[len(data.records)]
    assert plain.class_map.shape == (60, 80) and torch.equal(mirrored.class_map, plain.class_map.flip(1))
    from hitlgrasp.structures.scene import CLASSES

    present = {CLASSES[c - 1] for c in plain.class_map.unique().tolist() if c}
    assert present and present <= set(plain.names.values())


def test_text_dropout_acts_in_training_only():
    model = tiny_model(text_dropout=0.5)
    model.train()
    model.text_encoder.eval()  # the transformer's own dropout off: what differs is the sentence vector's
    assert not torch.equal(model.encode_texts(["cup on box"]), model.encode_texts(["cup on box"]))
    model.eval()
    assert torch.equal(model.encode_texts(["cup on box"]), model.encode_texts(["cup on box"]))


def test_with_spelling_a_typo_grounds_as_the_word_it_mends_to_and_without_as_typed():
    image = torch.rand(1, 3, 72, 96)
    mended = tiny_model(spelling=True).eval()
    assert mended.sentences_as_read(["cup on boxx"]) == ["cup on box"]
    typo, clean = mended.ground(image, ["cup on boxx"])[0], mended.ground(image, ["cup on box"])[0]
    assert typo == clean
    as_typed = tiny_model().eval()
    assert as_typed.sentences_as_read(["cup on boxx"]) == ["cup on boxx"]


def test_with_wordnet_names_another_name_grounds_as_the_class_name():
    image = torch.rand(1, 3, 72, 96)
    named = tiny_model(wordnet_names=True, vocabulary=("<pad>", "<unk>", "pen", "on", "box")).eval()
    assert named.sentences_as_read(["biro on box"]) == ["pen on box"]
    assert named.ground(image, ["biro on box"])[0] == named.ground(image, ["pen on box"])[0]
    assert tiny_model().eval().sentences_as_read(["biro on box"]) == ["biro on box"]


def test_ground_image_says_how_it_read_the_sentence():
    from PIL import Image

    from hitlgrasp.models.grounding.inference import ground_image

    named = tiny_model(wordnet_names=True, vocabulary=("<pad>", "<unk>", "pen", "on", "box")).eval()
    answer = ground_image(named, Image.new("RGB", (96, 72)), "the Biro on the box", threshold=0.5)
    assert answer["read_as"] == "the pen on the box" and set(answer) >= {"found", "score"}


def test_with_name_heads_alone_only_unknown_modifiers_are_dropped():
    heads = tiny_model(name_heads=True).eval()
    assert heads.sentences_as_read(["combination pliers on biro box"]) == ["pliers on box"]
