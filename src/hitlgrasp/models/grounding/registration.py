"""The grounding model's entry in the task registry: ``hitlgrasp train grounding`` / ``eval grounding``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitlgrasp.models.grounding.config import GroundingRunConfig
from hitlgrasp.paths import DEFAULT_GROUNDING_WEIGHTS
from hitlgrasp.registry import EvalReport, EvalRequest, TaskSpec, register

PHRASINGS = {"robot": ("robot",), "human": ("human",), "all": ("robot", "human")}


def build_model(config: GroundingRunConfig) -> Any:
    from hitlgrasp.models.grounding.model import GroundingModel

    return GroundingModel(config.model)


def region_choice_config(config: GroundingRunConfig) -> GroundingRunConfig:
    """The run config of ``train.stage "region_choice"``: the model and eval settings of the trained model in
    ``train.grounding_from``, with this config's ``model.region_choice`` (or its defaults) and the sha256 of
    the region detector it names; ConfigError when either cannot be read."""
    from hitlgrasp.config import ConfigError
    from hitlgrasp.engine.checkpoint_info import CheckpointError, paths
    from hitlgrasp.models.grounding.config import RegionChoiceConfig
    from hitlgrasp.models.region_detector.cache import detector_path, file_sha256
    from hitlgrasp.registry import checkpoint_config, checkpoint_stem

    source = config.train.grounding_from
    if not source:
        raise ConfigError("train.stage region_choice needs train.grounding_from (a trained grounding checkpoint)")
    try:
        spec, trained, _ = checkpoint_config(Path(source))
    except (OSError, CheckpointError) as err:
        raise ConfigError(f"train.grounding_from: {err}") from None
    if spec.name != "grounding":
        raise ConfigError(f"train.grounding_from: {source} is a {spec.name} checkpoint, not grounding")
    choice = config.model.region_choice or RegionChoiceConfig()
    try:
        sha = file_sha256(paths(checkpoint_stem(detector_path(choice.detector)))[0])
    except OSError as err:
        raise ConfigError(f"model.region_choice.detector: {err}") from None
    model = trained.model.model_copy(update={"region_choice": choice.model_copy(update={"detector_sha256": sha})})
    return config.model_copy(update={"model": model, "eval": trained.eval})


def training(config: GroundingRunConfig, data: Path) -> tuple[Any, Any]:
    """The task (validating on val) and the train split with mirrored copies; the transformer's word
    vocabulary is built here from the training descriptions when the config has none."""
    from hitlgrasp.config import ConfigError
    from hitlgrasp.data.grounding_dataset import GroundingDataset
    from hitlgrasp.data.records import checked_train_and_val
    from hitlgrasp.language.words import Vocabulary
    from hitlgrasp.models.grounding.training import GroundingTask

    if config.train.stage == "region_choice":
        config = region_choice_config(config)
    m = config.model
    if config.train.class_map_weight and not m.dense_class_head:
        raise ConfigError("train.class_map_weight needs model.dense_class_head true")
    train_set, val_set = checked_train_and_val(GroundingDataset, data, m.width, m.height,
                                               class_maps=bool(config.train.class_map_weight))
    if m.encoder == "transformer" and not m.vocabulary:
        texts = [d.text for record in train_set.records for d in record.lvmrd.descriptions]
        vocabulary = tuple(Vocabulary.build(texts).tokens)
        config = config.model_copy(update={"model": m.model_copy(update={"vocabulary": vocabulary})})
    return GroundingTask(config, val_set), train_set


def eval_options() -> list[Any]:
    import click

    return [
        click.Option(["--encoder"], type=click.Choice(["bert", "transformer"]),
                     help="Which committed weights to score (default bert); with --checkpoint, a check."),
        click.Option(["--phrasing"], type=click.Choice(sorted(PHRASINGS)), default="all", show_default=True,
                     help="Which of the root's descriptions to ground (plus one absent-object sentence each)."),
        click.Option(["--queries"], type=click.Path(dir_okay=False, path_type=Path),
                     help='JSON lines {"image_id", "text", "subject"} (subject null: not in the scene) instead '
                          "of the root's descriptions."),
        click.Option(["--no-regions"], is_flag=True,
                     help="The one-stage model's own box, without choosing among the region detector's regions."),
    ]


def default_checkpoint(options: dict[str, Any]) -> Path:
    return DEFAULT_GROUNDING_WEIGHTS[options.get("encoder") or "bert"]


def _split_items(request: EvalRequest, config: GroundingRunConfig, reader: Any):
    from hitlgrasp.data.grounding_dataset import GroundingDataset, with_absent_queries

    styles = PHRASINGS[request.options["phrasing"]]
    data = GroundingDataset(request.data, request.split, config.model.width, config.model.height, styles=styles)
    count = min(request.limit or len(data), len(data))
    for i in range(count):
        sample = data[i]
        yield sample.image, sample.boxes, with_absent_queries(sample, styles), reader and reader.table(sample.image)


def _file_items(request: EvalRequest, config: GroundingRunConfig, reader: Any):
    from hitlgrasp.data.grounding_dataset import grounding_sample, read_query_file
    from hitlgrasp.data.records import SceneRecords

    records = SceneRecords(request.data)
    by_image = read_query_file(request.options["queries"], records)  # the whole file checked before any work
    ids = list(by_image)[: request.limit] if request.limit else list(by_image)
    for image_id in ids:
        sample = grounding_sample(records.record(image_id), config.model.width, config.model.height)
        yield sample.image, sample.boxes, by_image[image_id], reader and reader.table(sample.image)


def evaluate(model: Any, config: GroundingRunConfig, request: EvalRequest) -> EvalReport:
    from hitlgrasp.evaluation.grounding_eval import ground_outcomes, grounding_metrics
    from hitlgrasp.models.grounding.inference import grounding_threshold, region_reader

    encoder, queries = request.options.get("encoder"), request.options.get("queries")
    if encoder and config.model.encoder != encoder:
        raise ValueError(f"this checkpoint's encoder is {config.model.encoder}, not {encoder}")
    reader = region_reader(config, not request.options.get("no_regions"))
    threshold = grounding_threshold(config, reader is not None)
    if queries is not None:
        items = _file_items(request, config, reader)
        source = f"{queries}"
    else:
        items = _split_items(request, config, reader)
        source = f"{request.data} {request.split}, {request.options['phrasing']} phrasing"
    outcomes = ground_outcomes(model, items, config.eval.batch_size, config.eval.iou, request.progress)
    if not outcomes:
        raise ValueError("no sentence to ground")
    m = grounding_metrics(outcomes, threshold)
    how = "the box chosen among the detector's regions" if reader else "the model's own box"
    lines = [f"grounding ({config.model.encoder}, {how}) on {source}: {int(m['n'])} sentences, "
             f"{int(m['n_present'])} about an object in the scene, {int(m['n_absent'])} about one that is not; "
             f"threshold {threshold:.2f}",
             f"acc@0.5 {m['acc@0.5']:.1f}  rejected_absent {m['rejected_absent']:.1f}  "
             f"rejected_present {m['rejected_present']:.1f}"]
    keys = ("acc@0.5", "rejected_absent", "rejected_present")
    return EvalReport(lines, {k: round(m[k], 2) for k in keys} | {
        "n": int(m["n"]), "n_present": int(m["n_present"]), "n_absent": int(m["n_absent"]),
        "encoder": config.model.encoder, "threshold": threshold, "regions": reader is not None,
        "phrasing": None if queries else request.options["phrasing"], "queries": str(queries) if queries else None})


SPEC = register(TaskSpec(
    name="grounding",
    summary="One-stage visual grounding of a sentence to one box (or not found), with BERT or a Transformer.",
    config_class=GroundingRunConfig,
    build_model=build_model,
    training=training,
    evaluate=evaluate,
    default_checkpoint=default_checkpoint,
    eval_options=eval_options,
))
