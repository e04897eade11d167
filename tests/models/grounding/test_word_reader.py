import pytest
import torch

from hitlgrasp.data.scene_graph import RELATIONS
from hitlgrasp.models.grounding.model import GroundingModel
from hitlgrasp.models.grounding.word_reader import WordReader, training_names
from hitlgrasp.structures.scene import CLASSES
from tiny import tiny_grounding

VOCABULARY = ("<pad>", "<unk>", "cup", "on", "box", "the", "pen")


def test_training_names_are_the_grammars_and_the_paraphrases_never_the_held_out_sets():
    from hitlgrasp.language.heldout import SYNONYMS

    names = training_names()
    assert len(names) == len(CLASSES) and all(names)
    said = {name for per_class in names for name in per_class}
    assert "umbrella" in said and "brolly" not in said
    assert not said & {s for c, synonyms in SYNONYMS.items() for s in synonyms if s != c}


def test_the_reader_tells_which_of_two_names_is_the_subject_from_word_order():
    """Sentences "A on B" and "B on A" hold the same words: a mean of them cannot tell the subject, the
    reader must."""
    torch.manual_seed(0)
    words = torch.randn(len(CLASSES) + 1, 16)  # one vector per class name, and one for "on"
    reader = WordReader(16, 16, 1, 8)
    optimiser = torch.optim.Adam(reader.parameters(), lr=3e-3)
    pairs = torch.randint(len(CLASSES), (256, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    tokens = torch.stack([words[pairs[:, 0]], words[len(CLASSES)].expand(len(pairs), -1), words[pairs[:, 1]]], 1)
    mask = torch.ones(len(pairs), 3, dtype=torch.bool)
    relation = torch.zeros(len(pairs), dtype=torch.long)
    for _ in range(150):
        loss = reader.loss(tokens, mask, pairs[:, 0], pairs[:, 1], relation)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    reader.eval()
    swapped = reader(tokens.flip(1), mask)
    assert (swapped.subject.argmax(1) == pairs[:, 1]).float().mean() > 0.9
    assert (swapped.object.argmax(1) == pairs[:, 0]).float().mean() > 0.9


def test_name_prototypes_name_a_word_the_heads_never_learnt_by_its_closeness_to_a_class():
    torch.manual_seed(0)
    prototypes = torch.randn(len(CLASSES), 16)
    reader = WordReader(16, 16, 0, 8, names="prototypes").eval()
    assert reader.subject is None and reader.object is None  # nothing learnt names a class
    reader.set_prototypes(prototypes)
    cup = CLASSES.index("cup")
    unseen = prototypes[cup] + 0.1 * torch.randn(16)  # a new name near the cup's names
    reading = reader(unseen.view(1, 1, 16), torch.ones(1, 1, dtype=torch.bool))
    assert int(reading.subject.argmax()) == cup and int(reading.object.argmax()) == cup
    assert reading.relation.shape == (1, len(RELATIONS))


def word_model(**choice) -> GroundingModel:
    torch.manual_seed(0)
    config = tiny_grounding(model={"vocabulary": VOCABULARY, "region_choice": {"reader": "words", **choice}})
    return GroundingModel(config.model).eval()


def test_a_sentence_reads_the_same_alone_cached_or_beside_a_longer_one():
    model = word_model()
    model.text_encoder.requires_grad_(False)  # frozen, as in the region choice stage: its words are cached
    alone = model.read_sentences(["the cup on the box"])
    again = model.read_sentences(["the cup on the box"])
    beside = model.read_sentences(["pen", "the cup on the box", "the pen on the cup on the box"])
    assert len(model._words_cache) == 3
    for field in ("subject", "object", "relation"):
        assert torch.allclose(getattr(alone, field), getattr(again, field))
        assert torch.allclose(getattr(alone, field)[0], getattr(beside, field)[1], atol=1e-5)


def test_name_prototypes_need_the_frozen_pretrained_encoder():
    with pytest.raises(ValueError, match="names prototypes"):
        word_model(names="prototypes")


def test_a_prototype_weight_lets_learnt_names_read_a_name_near_a_class_and_zero_changes_nothing():
    torch.manual_seed(0)
    prototypes = torch.randn(len(CLASSES), 16)
    reader = WordReader(16, 16, 0, 8).eval()
    cup = CLASSES.index("cup")
    unseen = (prototypes[cup] + 0.1 * torch.randn(16)).view(1, 1, 16)
    mask = torch.ones(1, 1, dtype=torch.bool)
    alone = reader(unseen, mask)
    reader.set_prototype_weight(3.0)
    with pytest.raises(RuntimeError, match="never set"):
        reader(unseen, mask)
    reader.set_prototypes(prototypes)
    added = reader(unseen, mask)
    assert added.subject[0, cup] > alone.subject[0, cup] and int(added.subject.argmax()) == cup
    assert torch.allclose(added.relation, alone.relation)
    reader.set_prototype_weight(0.0)
    assert torch.allclose(reader(unseen, mask).subject, alone.subject)
    for names in ("prototypes", "both"):
        with pytest.raises(ValueError, match="prototypes already"):
            WordReader(16, 16, 0, 8, names=names).set_prototype_weight(1.0)


def test_a_prototype_weight_needs_the_frozen_pretrained_encoder_and_follows_into_the_config():
    with pytest.raises(ValueError, match="prototype_weight 1.0"):
        word_model(prototype_weight=1.0)
    model = word_model()
    with pytest.raises(ValueError, match="frozen pretrained encoder"):
        model.set_prototype_weight(1.0)
    assert model.config.region_choice.prototype_weight == 0.0
    model.set_prototype_weight(0.0)
    assert model.config.region_choice.prototype_weight == 0.0


def test_a_prototype_weight_set_on_a_built_bert_model_computes_its_prototypes():
    torch.manual_seed(0)
    model = GroundingModel(tiny_grounding("bert", model={"region_choice": {"reader": "words"}}).model).eval()
    before = model.read_sentences(["hand me the brolly"])
    model.set_prototype_weight(2.0)
    assert model.config.region_choice.prototype_weight == 2.0
    assert model.sentence_parts.prototypes.shape == (len(CLASSES), model.text_encoder.out_dim)
    after = model.read_sentences(["hand me the brolly"])
    assert not torch.allclose(before.subject, after.subject)
    assert torch.allclose(before.relation, after.relation)
