"""Issue 18's measurement: corrupted copies of the sample root through ``hitlgrasp data validate``, and bad
command lines through the installed ``hitlgrasp``.

Counts, over every case: tracebacks (a Python traceback, or exit code 3, the internal-error line), hangs
(no answer within the time limit), files changed that the command was not asked to write, and, for roots,
corruptions accepted as valid. The corruptions are drawn from their own seeded generator, wider than the
fuzz test's (``tests/data/test_fuzz.py``): any file truncated, bytes flipped, inserted or replaced,
a JSON leaf given another type or an impossible value, keys dropped or added, XML elements dropped,
duplicated or given junk text, grasp lines broken, split files given unknown ids, images swapped for
other formats or huge headers, files replaced by folders, pipes, symlink loops, endless devices.
Some byte-level corruptions can leave a root valid (a flipped bit inside a JPEG's entropy data still
decodes to an image): the accepted cases are listed by kind so that a person can judge them.

    python benchmarks/hostile_input.py --roots 1000 --json runs/hostile_input.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

from hitlgrasp.data.validate import validate_root

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "sim"
HITLGRASP = str(Path(sys.executable).with_name("hitlgrasp"))
ROOT_SECONDS = 20
COMMAND_SECONDS = 90
JUNK_VALUES = [None, "", "x", -1, -1e9, 1e300, 3.5, True, [], {}, [1, 2], {"a": 1}, 10**20, "NaN", "1e999"]
JUNK_TEXT = ["", "-5", "3.5", "1e309", "nan", "inf", "abc", "10000000000000000000000", "\u00e9\u00e9", "<x/>"]


# --- corruptions of a root ------------------------------------------------------------------------------
def all_files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file() and not p.is_symlink())


def pick(root: Path, rng: random.Random, folder: str | None = None) -> Path:
    files = [p for p in all_files(root) if folder is None or p.parent.name == folder]
    return rng.choice(files)


def truncate_any(root: Path, rng: random.Random) -> None:
    path = pick(root, rng)
    data = path.read_bytes()
    path.write_bytes(data[: rng.randint(0, max(0, int(len(data) * 0.95)))])


def flip_bytes(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, rng.choice(["Annotations", "LVMRD", "Grasps", "Main", "Meta"]))
    data = bytearray(path.read_bytes())
    for _ in range(rng.randint(1, 8)):
        if data:
            data[rng.randrange(len(data))] = rng.randrange(256)
    path.write_bytes(bytes(data))


def replace_with_junk_bytes(root: Path, rng: random.Random) -> None:
    path = pick(root, rng)
    path.write_bytes(rng.randbytes(rng.randint(0, 2000)))


def special_file(root: Path, rng: random.Random) -> None:
    path = pick(root, rng)
    path.unlink()
    kind = rng.choice(["folder", "fifo", "loop", "zero", "dangling", "folder-of-files"])
    if kind == "folder":
        path.mkdir()
    elif kind == "folder-of-files":
        path.mkdir()
        (path / "inner.txt").write_text("x")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "loop":
        path.symlink_to(path)
    elif kind == "zero":
        path.symlink_to("/dev/zero")
    else:
        path.symlink_to(root / "no-such-file")


def delete_file(root: Path, rng: random.Random) -> None:
    folder = rng.choice(["JPEGImages", "Annotations", "Grasps", "LVMRD", "Depth", "Segmentation", "Meta"])
    if (root / folder).is_dir() and any((root / folder).iterdir()):
        pick(root, rng, folder).unlink()
    else:
        pick(root, rng).unlink()


def folder_replaced(root: Path, rng: random.Random) -> None:
    folder = root / rng.choice(["JPEGImages", "Annotations", "Grasps", "LVMRD", "ImageSets"])
    shutil.rmtree(folder)
    if rng.random() < 0.5:
        folder.write_text("not a folder")
    else:
        folder.symlink_to(folder)


def json_leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from json_leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from json_leaves(v, (*path, i))
    yield path


def set_at(node, path, value):
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def json_leaf(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, "LVMRD")
    data = json.loads(path.read_text())
    where = rng.choice([p for p in json_leaves(data) if p])
    old = data
    for key in where:
        old = old[key]
    value = rng.choice([v for v in JUNK_VALUES if type(v) is not type(old)])
    set_at(data, where, value)
    text = json.dumps(data).replace('"NaN"', "NaN") if rng.random() < 0.3 else json.dumps(data)
    path.write_text(text)


def json_keys(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, "LVMRD")
    data = json.loads(path.read_text())
    containers = [p for p in json_leaves(data) if isinstance(_at(data, p), dict) and _at(data, p)]
    node = _at(data, rng.choice(containers))
    if rng.random() < 0.5:
        del node[rng.choice(sorted(node))]
    else:
        node["unexpected_" + str(rng.randrange(100))] = 1
    path.write_text(json.dumps(data))


def _at(data, path):
    for key in path:
        data = data[key]
    return data


def impossible_lvmrd(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, "LVMRD")
    data = json.loads(path.read_text())
    n = len(data.get("surface", []))
    choice = rng.randrange(8)
    if choice == 0:
        data["surface"] = data["surface"][:-1]
    elif choice == 1:
        data["collision_free"] = sorted(set(data["collision_free"]) | {rng.randint(50, 99)})
    elif choice == 2 and data["descriptions"]:
        data["descriptions"][0]["subject"] = rng.randint(50, 99)
    elif choice == 3:
        data["scene_graph"].setdefault("on", []).append([1, 1])
    elif choice == 4:
        data["image_id"] = "99999"
    elif choice == 5 and data["descriptions"]:
        data["descriptions"][0]["relation"] = "inside"
    elif choice == 6:
        data["scene_graph"]["on"] = [[1, 2], [2, 1]]
    else:
        data["surface"] = [True] * (n + 3)
    path.write_text(json.dumps(data))


def xml_element(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, "Annotations")
    text = path.read_text()
    tags = sorted({t for t in ("xmin", "ymin", "xmax", "ymax", "index", "name", "width", "height", "num")
                   if f"<{t}>" in text})
    tag = rng.choice(tags)
    start = text.find(f"<{tag}>")
    end = text.find(f"</{tag}>", start) + len(f"</{tag}>")
    choice = rng.randrange(3)
    if choice == 0:
        text = text[:start] + text[end:]  # dropped
    elif choice == 1:
        text = text[:start] + f"<{tag}>{rng.choice(JUNK_TEXT)}</{tag}>" + text[end:]
    else:
        obj_start, obj_end = text.find("<object>"), text.find("</object>") + len("</object>")
        text = text[:obj_end] + text[obj_start:obj_end] + text[obj_end:]  # an object twice
    path.write_text(text)


def grasp_line(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, "Grasps")
    lines = path.read_text().splitlines() or ["0 0 1 1 2 2 3 3 1"]
    n = rng.randrange(len(lines))
    fields = lines[n].split()
    choice = rng.randrange(4)
    if choice == 0:
        fields[rng.randrange(9)] = rng.choice(JUNK_TEXT[1:])  # the tenth is free text (docs/facts.md)
    elif choice == 1:
        fields = fields[: rng.randint(0, len(fields) - 1)]
    elif choice == 2:
        fields = [str(rng.choice([-1e6, 1e6, 5000])) for _ in range(8)] + fields[8:]
    else:
        fields = fields[:8] + ["99"]
    lines[n] = " ".join(fields)
    path.write_text("\n".join(lines) + "\n")


def split_file(root: Path, rng: random.Random) -> None:
    path = pick(root, rng, "Main")
    ids = path.read_text().split()
    choice = rng.randrange(4)
    if choice == 0:
        ids.append("99999")
    elif choice == 1:
        ids.append("../../etc/passwd")
    elif choice == 2:
        path.write_bytes(b"\xff\xfe" + "\n".join(ids).encode("utf-16-le"))
        return
    else:
        ids.append("not an id")
    path.write_text("\n".join(ids) + "\n")


def image_swap(root: Path, rng: random.Random) -> None:
    from PIL import Image

    path = pick(root, rng, "JPEGImages")
    choice = rng.randrange(4)
    if choice == 0:
        Image.new("1", (rng.choice([20000, 65535]), rng.choice([20000, 65535]))).save(path, "PNG")
    elif choice == 1:
        Image.new("RGB", (31, 17)).save(path, "JPEG")  # a valid image of the wrong size
    elif choice == 2:
        path.write_text("GIF89a this is not an image")
    else:
        Image.new("RGB", (320, 240)).save(path, "GIF")


def nesting_and_stacks(root: Path, rng: random.Random) -> None:
    choice = rng.randrange(3)
    if choice == 0:
        pick(root, rng, "LVMRD").write_text("{\"a\":" * rng.randint(1000, 4000) + "1" + "}" * 10)
    elif choice == 1:
        count = rng.randint(101, 2000)
        objects = "".join(f"<object><name>box</name><bndbox><xmin>1</xmin><ymin>1</ymin><xmax>9</xmax>"
                          f"<ymax>9</ymax></bndbox><index>{i}</index><father><num>{i + 1}</num></father>"
                          f"</object>" for i in range(count))
        pick(root, rng, "Annotations").write_text(
            f"<annotation><size><width>320</width><height>240</height></size>{objects}</annotation>")
    else:
        path = pick(root, rng, "Annotations")
        text = path.read_text()
        path.write_text(text.replace("<father>", "<father><num>1</num><num>2</num>", 1).replace(
            "<?xml version=\"1.0\"", "<?xml version=\"1.0\" encoding=\"klingon\"", 1) if rng.random() < 0.5
            else "<!DOCTYPE a [<!ENTITY x \"xxxxxxxxxx\"><!ENTITY y \"&x;&x;&x;&x;&x;&x;&x;&x;\">]>"
                 "<annotation>&y;&y;&y;</annotation>")


CORRUPTIONS: list[Callable[[Path, random.Random], None]] = [
    truncate_any, flip_bytes, replace_with_junk_bytes, special_file, delete_file, folder_replaced, json_leaf,
    json_keys, impossible_lvmrd, xml_element, grasp_line, split_file, image_swap, nesting_and_stacks]


class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout


def tree_digest(root: Path) -> dict[str, str]:
    """Path -> sha256 (or the kind of a non-regular entry) of everything under ``root``."""
    out = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_symlink():
            out[key] = "link:" + os.readlink(path)
        elif path.is_file():
            out[key] = hashlib.sha256(path.read_bytes()).hexdigest()
        elif path.is_dir():
            out[key] = "dir"
        else:
            out[key] = "special"
    return out


def run_roots(count: int, seed: int, work: Path) -> dict:
    signal.signal(signal.SIGALRM, _alarm)
    outcome, accepted = Counter(), Counter()
    examples: list[str] = []
    for n in range(count):
        rng = random.Random(f"{seed}-{n}")
        corrupt = CORRUPTIONS[n % len(CORRUPTIONS)]
        root = work / f"root{n}"
        shutil.copytree(SAMPLE, root, symlinks=True)
        pristine = tree_digest(root)
        corrupt(root, rng)
        before = tree_digest(root)
        if before == pristine:  # this draw changed nothing: not a corrupted root
            outcome["unchanged by the draw"] += 1
            _remove(root)
            continue
        signal.alarm(ROOT_SECONDS)
        try:
            report = validate_root(root)
            signal.alarm(0)
            if report.ok:
                outcome["accepted"] += 1
                accepted[corrupt.__name__] += 1
                examples.append(f"{corrupt.__name__} seed {seed}-{n}")
            else:
                outcome["refused"] += 1
                if not all(str(p).count(": ") >= 2 for p in report.problems):
                    outcome["problem line not 'file: field: message'"] += 1
        except Timeout:
            outcome["hang"] += 1
            examples.append(f"hang: {corrupt.__name__} seed {seed}-{n}")
        except Exception as err:  # the measurement: any exception is a traceback a user would see
            signal.alarm(0)
            outcome["traceback"] += 1
            examples.append(f"traceback: {corrupt.__name__} seed {seed}-{n}: {type(err).__name__}: {err}"[:300])
        if tree_digest(root) != before:
            outcome["files changed"] += 1
        _remove(root)
    return {"roots": count, "outcomes": dict(outcome), "accepted_by_corruption": dict(accepted),
            "accepted_percent": round(100 * outcome["accepted"] / max(1, count - outcome["unchanged by the draw"]), 2),
            "examples": examples[:40]}


def _remove(root: Path) -> None:
    for path in [root, *root.rglob("*")]:
        if path.is_dir() and not path.is_symlink():
            path.chmod(0o755)
    shutil.rmtree(root, ignore_errors=True)


# --- bad command lines ----------------------------------------------------------------------------------
def command_cases(work: Path) -> list[tuple[str, list[str], list[str]]]:
    """(name, argv after ``hitlgrasp``, paths the command may write) in a workspace ``work`` that holds
    ``root`` (a copy of the sample), ``files`` (bad inputs) and ``out`` (a folder with a file in it)."""
    root, f, out = work / "root", work / "files", work / "out"
    img = str(root / "JPEGImages" / "00001.jpg")
    ckpt = str(Path(__file__).resolve().parents[1] / "weights" / "grasp_kgpn")
    cases: list[tuple[str, list[str], list[str]]] = []

    def case(name: str, *argv: str, writes: tuple[str, ...] = ()) -> None:
        cases.append((name, [str(a) for a in argv], [str(w) for w in writes]))

    case("no command")
    case("unknown command", "fly")
    case("unknown option", "data", "validate", "--frobnicate", root)
    case("validate nothing", "data", "validate")
    case("validate missing", "data", "validate", work / "missing")
    case("validate a file", "data", "validate", f / "text.txt")
    case("validate a fifo", "data", "validate", f / "fifo")
    case("validate empty folder", "data", "validate", f / "empty")
    case("validate a symlink loop", "data", "validate", f / "loop")
    case("validate root's image folder", "data", "validate", root / "JPEGImages")
    for value in ("0", "-5", "abc", "1e3", "100000", ""):
        case(f"generate --scenes {value!r}", "data", "generate", "--out", work / "new", "--scenes", value)
    for value in ("0", "65", "x"):
        case(f"generate --workers {value!r}", "data", "generate", "--out", work / "new", "--scenes", "2",
             "--workers", value)
    for value in ("0x0", "abc", "99999x99999", "-320x240", "320x"):
        case(f"generate --image-size {value}", "data", "generate", "--out", work / "new", "--scenes", "2",
             "--image-size", value)
    case("generate into the sample root", "data", "generate", "--out", root, "--scenes", "3")
    case("generate into a root of another seed", "data", "generate", "--out", root, "--scenes", "20", "--seed", "7")
    case("generate into a folder with files", "data", "generate", "--out", out, "--scenes", "2")
    case("generate into a file", "data", "generate", "--out", f / "text.txt", "--scenes", "2")
    case("generate --domain moon", "data", "generate", "--out", work / "new", "--scenes", "2", "--domain", "moon")
    case("build-lvmrd into its own root", "data", "build-lvmrd", root, "--out", root)
    case("build-lvmrd into a folder with files", "data", "build-lvmrd", root, "--out", out)
    case("build-lvmrd from missing", "data", "build-lvmrd", work / "missing", "--out", work / "new")
    case("build-lvmrd from empty", "data", "build-lvmrd", f / "empty", "--out", work / "new")
    case("build-lvmrd --seed x", "data", "build-lvmrd", root, "--out", work / "new", "--seed", "x")
    case("show onto the dataset's image", "data", "show", root, "00001", "--out", img)
    case("show onto the dataset's image --force", "data", "show", root, "00001", "--out", img, "--force")
    case("show onto an existing file", "data", "show", root, "00001", "--out", out / "keep.txt")
    case("show unknown id", "data", "show", root, "99999", "--out", work / "x.png")
    case("show path-like id", "data", "show", root, "../00001", "--out", work / "x.png")
    case("show into missing folder", "data", "show", root, "00001", "--out", work / "missing" / "x.png")
    case("show into a folder", "data", "show", root, "00001", "--out", out)
    case("heldout-queries over an existing file", "data", "heldout-queries", "--data", root, "--out",
         out / "keep.txt")
    case("heldout-queries --per-image 0", "data", "heldout-queries", "--data", root, "--out", work / "q.jsonl",
         "--per-image", "0")
    case("heldout-queries bad split", "data", "heldout-queries", "--data", root, "--split", "dev", "--out",
         work / "q.jsonl")
    case("heldout-queries corrupt root", "data", "heldout-queries", "--data", f / "broken_root", "--out",
         work / "q.jsonl")
    case("train unknown task", "train", "dance", "--data", root, "--out", work / "run")
    for task in ("grasp", "grounding"):
        case(f"train {task} no data", "train", task, "--out", work / "run")
        case(f"train {task} missing data", "train", task, "--data", work / "missing", "--out", work / "run")
        case(f"train {task} broken config", "train", task, "--data", root, "--config", f / "bad.json", "--out",
             work / "run")
        case(f"train {task} list config", "train", task, "--data", root, "--config", f / "list.json", "--out",
             work / "run")
        case(f"train {task} config with a string lr", "train", task, "--data", root, "--config",
             f / "string_lr.json", "--out", work / "run")
        case(f"train {task} unknown key", "train", task, "--data", root, "--set", "train.speed=3", "--out",
             work / "run")
        case(f"train {task} batch 0", "train", task, "--data", root, "--set", "train.batch_size=0", "--out",
             work / "run")
        case(f"train {task} epochs 0", "train", task, "--data", root, "--set", "train.epochs=0", "--out",
             work / "run")
        case(f"train {task} malformed --set", "train", task, "--data", root, "--set", "lr", "--out", work / "run")
        case(f"train {task} --set bad JSON", "train", task, "--data", root, "--set", "train.lr={", "--out",
             work / "run")
        case(f"train {task} into a folder with files", "train", task, "--data", root, "--out", out)
        case(f"train {task} into another task's run", "train", task, "--data", root, "--out", f / "other_run")
        case(f"train {task} on a corrupt root", "train", task, "--data", f / "broken_root", "--out", work / "run")
        case(f"train {task} --processes 0", "train", task, "--data", root, "--out", work / "run", "--processes", "0")
        case(f"eval {task} missing checkpoint", "eval", task, "--data", root, "--checkpoint", work / "missing")
        case(f"eval {task} list checkpoint", "eval", task, "--data", root, "--checkpoint", f / "list_ckpt")
        case(f"eval {task} non-UTF-8 checkpoint", "eval", task, "--data", root, "--checkpoint", f / "binary_ckpt")
        case(f"eval {task} truncated weights", "eval", task, "--data", root, "--checkpoint", f / "truncated_ckpt")
        case(f"eval {task} --json into missing folder", "eval", task, "--data", root, "--json",
             work / "missing" / "m.json", *(["--mode", "oracle"] if task == "grasp" else []))
        case(f"eval {task} --json onto a folder", "eval", task, "--data", root, "--json", out,
             *(["--mode", "oracle"] if task == "grasp" else []))
        case(f"eval {task} --limit 0", "eval", task, "--data", root, "--limit", "0")
        case(f"eval {task} --set model key", "eval", task, "--data", root, "--set", "model.width=3")
        case(f"eval {task} on a corrupt root", "eval", task, "--data", f / "broken_root",
             *(["--mode", "oracle"] if task == "grasp" else []))
    case("eval grasp without --mode", "eval", "grasp", "--data", root)
    case("eval grasp --any-free with oracle", "eval", "grasp", "--data", root, "--mode", "oracle", "--any-free")
    case("eval grounding with the grasp checkpoint", "eval", "grounding", "--data", root, "--checkpoint", ckpt)
    case("eval grounding bad queries", "eval", "grounding", "--data", root, "--queries", f / "bad.jsonl")
    case("eval grounding queries naming unknown images", "eval", "grounding", "--data", root, "--queries",
         f / "unknown_ids.jsonl")
    case("eval grounding queries a fifo", "eval", "grounding", "--data", root, "--queries", f / "fifo")
    case("ground empty text", "ground", img, "")
    case("ground whitespace", "ground", img, "   ")
    case("ground nonsense", "ground", img, "qwxz vbnm plkj")
    case("ground 10,000 characters", "ground", img, "box " * 2500)
    case("ground control characters", "ground", img, "box\x01\x07 on table")
    case("ground missing image", "ground", work / "missing.jpg", "box on towel")
    case("ground corrupt image", "ground", f / "corrupt.jpg", "box on towel")
    case("ground huge image header", "ground", f / "huge.png", "box on towel")
    case("ground a text file", "ground", f / "text.txt", "box on towel")
    case("ground a folder", "ground", out, "box on towel")
    case("ground a fifo", "ground", f / "fifo", "box on towel")
    case("ground with a grasp checkpoint", "ground", img, "box on towel", "--checkpoint", ckpt)
    case("export over existing weights", "export", ckpt, "--out", out / "keep")
    case("export missing checkpoint", "export", work / "missing", "--out", work / "exported")
    case("export list checkpoint", "export", f / "list_ckpt", "--out", work / "exported")
    case("export into missing folder", "export", ckpt, "--out", work / "missing" / "x")
    return cases


def prepare_workspace(work: Path) -> None:
    from PIL import Image

    shutil.copytree(SAMPLE, work / "root")
    f, out = work / "files", work / "out"
    f.mkdir()
    out.mkdir()
    (out / "keep.txt").write_text("the user's own file\n")
    (out / "keep.json").write_text('{"task": "grasp"}')
    (out / "keep.safetensors").write_bytes(b"the user's own weights")
    (f / "text.txt").write_text("just text\n")
    (f / "empty").mkdir()
    os.mkfifo(f / "fifo")
    (f / "loop").symlink_to(f / "loop")
    (f / "bad.json").write_text("{ not json")
    (f / "list.json").write_text("[1, 2, 3]")
    (f / "string_lr.json").write_text('{"train": {"lr": "1e-3"}}')
    (f / "list_ckpt.json").write_text("[]")
    (f / "list_ckpt.safetensors").write_bytes(b"")
    (f / "binary_ckpt.json").write_bytes(b"\xff\xfe\x00garbage")
    (f / "binary_ckpt.safetensors").write_bytes(b"")
    weights = Path(__file__).resolve().parents[1] / "weights"
    shutil.copy(weights / "grasp_kgpn.json", f / "truncated_ckpt.json")
    (f / "truncated_ckpt.safetensors").write_bytes((weights / "grasp_kgpn.safetensors").read_bytes()[:5000])
    (f / "bad.jsonl").write_text('{"image_id": "00001", "text": 5, "subject": "x"}\nnot json\n')
    (f / "unknown_ids.jsonl").write_text('{"image_id": "99999", "text": "box on towel", "subject": 1}\n')
    (f / "corrupt.jpg").write_bytes((work / "root" / "JPEGImages" / "00001.jpg").read_bytes()[:600])
    Image.new("1", (30000, 30000)).save(f / "huge.png")
    shutil.copytree(SAMPLE, f / "broken_root")
    for split in ("train", "val", "test"):  # one broken annotation in each split
        first = (f / "broken_root" / "ImageSets" / "Main" / f"{split}.txt").read_text().split()[0]
        (f / "broken_root" / "Annotations" / f"{first}.xml").write_text("<annotation><object>")
    (f / "other_run").mkdir()
    for suffix in (".json", ".safetensors"):  # a finished run of another task
        shutil.copy(weights / f"grounding_bert{suffix}", f / "other_run" / f"last{suffix}")


def run_commands(work: Path) -> dict:
    prepare_workspace(work)
    outcome = Counter()
    failures: list[str] = []
    env = dict(os.environ, OMP_NUM_THREADS="1", HITLGRASP_DEBUG="")
    env.pop("HITLGRASP_DEBUG")
    cases = command_cases(work)
    for name, argv, writes in cases:
        before = tree_digest(work)
        start = time.monotonic()
        try:
            done = subprocess.run([HITLGRASP, *argv], capture_output=True, text=True, timeout=COMMAND_SECONDS,
                                  env=env, stdin=subprocess.DEVNULL)
            stderr = done.stderr
            if "Traceback (most recent call last)" in stderr + done.stdout or done.returncode == 3:
                outcome["traceback"] += 1
                failures.append(f"traceback: {name}: {stderr.strip().splitlines()[-1:]}")
            elif done.returncode == 0:
                outcome["accepted"] += 1
                failures.append(f"exit 0: {name}")
            else:
                outcome[f"exit {done.returncode}"] += 1
                if not stderr.strip():
                    outcome["no message"] += 1
                    failures.append(f"no message: {name}")
        except subprocess.TimeoutExpired:
            outcome["hang"] += 1
            failures.append(f"hang: {name}")
        after = tree_digest(work)
        allowed = {str(Path(w).relative_to(work)) for w in writes}
        changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
        changed = {k for k in changed if not any(k == a or k.startswith(a + "/") for a in allowed)}
        changed = {k for k in changed if k.split("/")[0] not in ("new", "run", "exported") and k != "x.png"
                   and k != "q.jsonl"}
        if changed:
            outcome["files changed"] += 1
            failures.append(f"changed {sorted(changed)[:5]}: {name}")
        outcome["seconds"] += round(time.monotonic() - start, 1)
        for scratch in ("new", "run", "exported", "x.png", "q.jsonl"):
            target = work / scratch
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
    return {"command_lines": len(cases), "outcomes": dict(outcome), "failures": failures}


def as_plain_user() -> list[str] | None:
    """A prefix that runs a command without root's power to read and write past permission bits (root
    keeps its uid but loses CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH), or nothing when we are not root;
    None when that is impossible here."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    caps = "-dac_override,-dac_read_search"
    return [setpriv, f"--bounding-set={caps}", f"--inh-caps={caps}"] if setpriv else None


def run_permissions(work: Path) -> dict:
    """Files and folders the user may not read, outputs they may not write: each must be a problem line."""
    prefix = as_plain_user()
    if prefix is None:
        return {"skipped": "running as root without setpriv"}
    cases = []
    for target, mode in [("JPEGImages/00002.jpg", 0), ("Annotations/00002.xml", 0), ("LVMRD/00002.json", 0),
                         ("Grasps/00002.txt", 0), ("ImageSets/Main/test.txt", 0), ("Depth/00002.png", 0),
                         ("Annotations", 0), ("LVMRD", 0), ("JPEGImages", 0), ("ImageSets/Main", 0),
                         ("Annotations", 0o311)]:
        cases.append((f"validate with {target} mode {mode:o}", target, mode, ["data", "validate", "{root}"]))
    cases += [("generate into an unwritable folder", ".", 0o555, ["data", "generate", "--out", "{root}/new",
                                                                   "--scenes", "1"]),
              ("show into an unwritable folder", ".", 0o555, ["data", "show", "{root}", "00001", "--out",
                                                              "{root}/x.png"]),
              ("heldout-queries into an unwritable folder", ".", 0o555,
               ["data", "heldout-queries", "--data", "{root}", "--out", "{root}/q.jsonl"]),
              ("eval grasp --json into an unwritable folder", ".", 0o555,
               ["eval", "grasp", "--data", "{root}", "--mode", "oracle", "--limit", "1", "--json", "{root}/m.json"])]
    outcome = Counter()
    failures = []
    env = dict(os.environ, OMP_NUM_THREADS="1", HOME=str(work))
    for n, (name, target, mode, argv) in enumerate(cases):
        root = work / f"perm{n}"
        shutil.copytree(SAMPLE, root)
        for path in [root, *root.rglob("*")]:
            path.chmod(0o755 if path.is_dir() else 0o644)
        (root / target).chmod(mode)
        before = tree_digest(root)
        try:
            done = subprocess.run([*prefix, HITLGRASP, *[a.format(root=root) for a in argv]], capture_output=True,
                                  text=True, timeout=COMMAND_SECONDS, env=env, stdin=subprocess.DEVNULL)
            if "Traceback (most recent call last)" in done.stderr or done.returncode == 3:
                outcome["traceback"] += 1
                failures.append(f"traceback: {name}: {done.stderr.strip().splitlines()[-1:]}")
            elif done.returncode != 1 or not done.stderr.strip() or done.stderr.startswith("setpriv"):
                outcome[f"exit {done.returncode}"] += 1
                failures.append(f"exit {done.returncode}: {name}: {done.stderr.strip()[-200:]}")
            else:
                outcome["refused with a message"] += 1
        except subprocess.TimeoutExpired:
            outcome["hang"] += 1
            failures.append(f"hang: {name}")
        (root / target).chmod(0o755)
        if tree_digest(root) != before:
            outcome["files changed"] += 1
            failures.append(f"changed: {name}")
        _remove(root)
    return {"cases": len(cases), "outcomes": dict(outcome), "failures": failures}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--roots", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-commands", action="store_true")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    result = {}
    with tempfile.TemporaryDirectory() as scratch:
        start = time.monotonic()
        result["roots"] = run_roots(args.roots, args.seed, Path(scratch))
        result["roots"]["seconds"] = round(time.monotonic() - start, 1)
        print(json.dumps(result["roots"], indent=1))
        if not args.no_commands:
            (Path(scratch) / "cmd").mkdir()
            result["commands"] = run_commands(Path(scratch) / "cmd")
            print(json.dumps(result["commands"], indent=1))
            (Path(scratch) / "perm").mkdir()
            result["permissions"] = run_permissions(Path(scratch) / "perm")
            print(json.dumps(result["permissions"], indent=1))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
