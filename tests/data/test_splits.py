from hitlgrasp.data.splits import make_splits, split_sizes


def test_paper_split_sizes():
    assert split_sizes(4676) == {"train": 3740, "val": 468, "test": 468}
    assert split_sizes(50) == {"train": 40, "val": 5, "test": 5}


def test_splits_are_disjoint_seeded_and_complete():
    ids = [f"{i:05d}" for i in range(100)]
    a, b = make_splits(ids, 1), make_splits(ids, 1)
    assert a == b and make_splits(ids, 2) != a
    assert sorted(a["train"] + a["val"] + a["test"]) == ids
