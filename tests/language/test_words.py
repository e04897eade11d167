from hitlgrasp.language.words import Vocabulary, swap_left_right, words


def test_left_and_right_swap_whole_words_only_and_keep_case():
    assert swap_left_right("cup left of box") == "cup right of box"
    assert swap_left_right("Right of the box, the leftover cup on the left") == \
        "Left of the box, the leftover cup on the right"
    assert swap_left_right(swap_left_right("the pen to the left of the mug")) == "the pen to the left of the mug"


def test_vocabulary_maps_unseen_words_to_the_unknown_token():
    vocab = Vocabulary.build(["apple on box", "box under apple"])
    assert vocab.tokens[:2] == ["<pad>", "<unk>"] and len(vocab) == 6
    assert vocab.encode("apple on carton", 10) == [vocab.ids["apple"], vocab.ids["on"], 1]
    assert vocab.encode("", 10) == [1]
    assert words("Can you grab the mug?") == ["can", "you", "grab", "the", "mug", "?"]
