"""The region detector: torchvision's Faster R-CNN over a compact Darknet with a feature pyramid.

Trained from scratch on generated scenes for the 31 classes. Besides boxes, classes and scores it
returns one feature vector per region (the box head's representation of that region), which the
captioner and the scene-graph baseline read, so that the image is encoded once for all of them.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import torch
from torch import Tensor, nn
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.ops import batched_nms

from hitlgrasp.models.darknet import build_visual
from hitlgrasp.models.dense_classes import dense_class_heads, dense_class_loss
from hitlgrasp.models.fast_inference import FastInference
from hitlgrasp.models.region_detector.box_voting import VotingRoIHeads
from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.models.region_detector.crop_classifier import CropClassifier, training_boxes
from hitlgrasp.models.threaded_roi_align import ThreadedMultiScaleRoIAlign
from hitlgrasp.structures.scene import CLASSES

IMAGE_MEAN = (0.485, 0.456, 0.406)
IMAGE_STD = (0.229, 0.224, 0.225)
LEVELS = ("8", "16", "32")


@dataclass
class Regions:
    """One image's detections, best first, in the pixels of the image given: ``boxes`` (N, 4) x1 y1 x2 y2,
    ``labels`` (N,) class ids into CLASSES, ``scores`` (N,), ``features`` (N, feature_dim), and, from a
    detector with a crop classifier, ``class_scores`` (N, C): what it would score each detection's box as
    every class (``scores`` is the entry of ``labels``), for the models that weigh other readings."""

    boxes: Tensor
    labels: Tensor
    scores: Tensor
    features: Tensor
    class_scores: Tensor | None = None

    @property
    def names(self) -> list[str]:
        return [CLASSES[i] for i in self.labels.tolist()]


class PyramidBackbone(nn.Module):
    """What torchvision's detection models expect of a backbone: ``out_channels`` and an ordered dict of
    feature maps, here the Darknet's pyramid at strides 8, 16 and 32."""

    def __init__(self, config: RegionDetectorConfig):
        super().__init__()
        self.body = build_visual("compact", config.channels, config.blocks, config.pyramid)
        self.out_channels = config.pyramid

    def forward(self, x: Tensor) -> OrderedDict[str, Tensor]:
        feats = self.body(x)
        return OrderedDict((str(s), feats[s]) for s in sorted(feats))


class RegionDetector(nn.Module):
    def __init__(self, config: RegionDetectorConfig):
        super().__init__()
        self.config = config
        backbone = PyramidBackbone(config)
        anchors = AnchorGenerator(sizes=config.anchor_sizes,
                                  aspect_ratios=(tuple(config.aspect_ratios),) * len(config.anchor_sizes))
        pool = ThreadedMultiScaleRoIAlign(featmap_names=list(LEVELS), output_size=7, sampling_ratio=2)
        head = TwoMLPHead(config.pyramid * 7 * 7, config.feature_dim)
        self.detector = FasterRCNN(
            backbone, num_classes=None, min_size=min(config.width, config.height),
            max_size=max(config.width, config.height), image_mean=list(IMAGE_MEAN), image_std=list(IMAGE_STD),
            rpn_anchor_generator=anchors, box_roi_pool=pool, box_head=head,
            box_predictor=FastRCNNPredictor(config.feature_dim, len(CLASSES) + 1),
            rpn_pre_nms_top_n_train=2 * config.rpn_post_nms_train, rpn_post_nms_top_n_train=config.rpn_post_nms_train,
            rpn_pre_nms_top_n_test=2 * config.rpn_post_nms_test, rpn_post_nms_top_n_test=config.rpn_post_nms_test,
            box_batch_size_per_image=config.rois_per_image, box_score_thresh=config.score_threshold,
            box_nms_thresh=config.nms_threshold, box_detections_per_img=config.detections_per_image)
        if config.box_voting != "none":  # the same module and parameters, with a voting postprocess
            self.detector.roi_heads.__class__ = VotingRoIHeads
            self.detector.roi_heads.detections_voted = config.box_voting == "detections"
        # training only: every pyramid cell's class, taught by segmentation maps (see dense_classes)
        self.dense_classes = (dense_class_heads(dict.fromkeys((int(level) for level in LEVELS), config.pyramid))
                              if config.dense_class_head else None)
        # a second stage that names each detected region from its own crop (crop_classifier.py)
        self.crop_classifier = CropClassifier(config.crop_classifier) if config.crop_classifier else None
        # the box head as the detector trained it, for the region vectors, once the box head trains on
        self.vector_head = TwoMLPHead(config.pyramid * 7 * 7, config.feature_dim) if config.vector_head else None
        # the encoder as the detector trained it, for the vector head and the grounding, once the encoder trains on
        self.vector_backbone = PyramidBackbone(config) if config.vector_backbone else None
        self._backbone = FastInference(backbone)  # folded and channels-last when not training
        self._vector_backbone = FastInference(self.vector_backbone) if self.vector_backbone is not None else None

    @property
    def shared_encoder(self) -> nn.Module:
        """The Darknet and pyramid whose features :meth:`detect_with_pyramid` returns and the region vectors
        read: the frozen copy when the encoder itself was trained on, else the encoder."""
        return (self.detector.backbone if self.vector_backbone is None else self.vector_backbone).body

    def trained_parameters(self, stage: str) -> list[nn.Parameter]:
        """What a training stage on a trained detector trains; the rest stays frozen."""
        if stage == "crop_classifier":
            return list(self.crop_classifier.parameters())
        if stage == "box_head":
            heads = self.detector.roi_heads
            return [*heads.box_head.parameters(), *heads.box_predictor.parameters()]
        if stage == "encoder":
            dense = [*self.dense_classes.parameters()] if self.dense_classes is not None else []
            return [*self.detector.parameters(), *dense]
        raise ValueError(f"no such stage: {stage}")

    def box_head_loss(self, images: Tensor, targets: list[dict[str, Tensor]]) -> dict[str, Tensor]:
        """The box head's class and box losses on the proposals that the frozen encoder and RPN make at test
        time (with the true boxes added, as torchvision samples them), so that it learns on what it will see."""
        d = self.detector
        d.backbone.eval()  # frozen: batch norm keeps its statistics; the RPN gives its test-time proposals
        d.rpn.eval()
        with torch.no_grad():
            batch, scaled = d.transform(list(images), [dict(t) for t in targets])
            features = OrderedDict(self._backbone(batch.tensors))
            proposals, _ = d.rpn(batch, features)
        return d.roi_heads(features, proposals, batch.image_sizes, scaled)[1]

    def crop_loss(self, images: Tensor, targets: list[dict[str, Tensor]], generator: torch.Generator
                  ) -> dict[str, Tensor]:
        """The crop classifier's cross entropy on jittered true boxes and background boxes of each image,
        each crop mirrored at random."""
        if self.crop_classifier is None:
            raise RuntimeError("this detector has no crop classifier (model.crop_classifier)")
        batch, scaled = self.detector.transform(list(images), [dict(t) for t in targets])
        pairs = [training_boxes(t["boxes"], t["labels"] - 1, self.crop_classifier.config, generator) for t in scaled]
        boxes, labels = [b for b, _ in pairs], torch.cat([y for _, y in pairs])
        if len(labels) == 0:
            return {"loss_crop_class": images.new_zeros(())}
        flip = torch.rand(len(labels), generator=generator) < 0.5
        logits = self.crop_classifier(batch.tensors, boxes, flip)
        return {"loss_crop_class": nn.functional.cross_entropy(logits, labels, label_smoothing=0.05)}

    def forward(self, images: Tensor, targets: list[dict[str, Tensor]], class_maps: Tensor | None = None,
                class_map_weight: float = 0.0) -> dict[str, Tensor]:
        """Training losses (RPN objectness and boxes, region classes and boxes); ``targets`` hold ``boxes``
        (M, 4) and ``labels`` (M,) class id + 1 (0 is the background). With ``class_maps`` (B, H, W) and
        the dense class head, also the dense class loss on the pyramid that the detector computed."""
        dense = class_maps is not None and class_map_weight > 0 and self.dense_classes is not None
        captured: dict[str, dict] = {}
        hook = (self.detector.backbone.register_forward_hook(lambda m, i, out: captured.update(feats=out))
                if dense else None)
        try:
            losses = self.detector(list(images), targets)
        finally:
            if hook is not None:
                hook.remove()
        if dense:
            feats = {int(k): v for k, v in captured["feats"].items()}
            losses["loss_dense_class"] = class_map_weight * dense_class_loss(self.dense_classes, feats, class_maps)
        return losses

    @torch.no_grad()
    def detect(self, images: Tensor) -> list[Regions]:
        """Detections with one feature vector each, for a batch of (3, H, W) images in [0, 1]."""
        return self.detect_with_pyramid(images)[0]

    @torch.no_grad()
    def detect_with_pyramid(self, images: Tensor) -> tuple[list[Regions], dict[int, Tensor]]:
        """:meth:`detect`, and the feature pyramid per stride of :attr:`shared_encoder`, of the batch as the
        detector padded it (to a multiple of 32 pixels, below and right): a model that reads a copy of that
        encoder, as the grounding model does, can share this one pass."""
        d = self.detector
        sizes = [tuple(image.shape[-2:]) for image in images]
        batch, _ = d.transform(list(images))
        features = OrderedDict(self._backbone(batch.tensors))  # the traced copy returns a plain dict
        proposals, _ = d.rpn(batch, features)
        detections, _ = d.roi_heads(features, proposals, batch.image_sizes)
        if self._vector_backbone is not None:
            features = OrderedDict(self._vector_backbone(batch.tensors))
        pooled = d.roi_heads.box_roi_pool(features, [det["boxes"] for det in detections], batch.image_sizes)
        vectors = (d.roi_heads.box_head if self.vector_head is None else self.vector_head)(pooled)
        if self.crop_classifier is not None:
            crops = self.detector.roi_heads.voted if self.config.box_voting == "crops" else None
            detections, vectors = self._renamed(batch.tensors, detections, vectors, crops)
        vectors = vectors.split([len(det["boxes"]) for det in detections])
        detections = d.transform.postprocess(detections, batch.image_sizes, sizes)
        regions = [Regions(det["boxes"], det["labels"] - 1, det["scores"], vec, det.get("class_scores"))
                   for det, vec in zip(detections, vectors)]
        return regions, {int(level): value for level, value in features.items()}

    def _renamed(self, images: Tensor, detections: list[dict[str, Tensor]], vectors: Tensor,
                 crop_boxes: list[Tensor] | None = None) -> tuple[list[dict[str, Tensor]], Tensor]:
        """Each detection (box b, class c, score s) scored again as s^(1-w) p(c|b)^w with the crop
        classifier's p and ``crop_weight`` w, and also offered as each of the crop classifier's
        ``labels_per_region`` likeliest classes for b, scored the same way; duplicates that now share a
        class are suppressed. Returns the detections (each with every class's score of its box,
        ``class_scores``) and the vectors (their source region's) that remain. ``crop_boxes`` (per image, one
        per detection): where the crop classifier crops instead of the detections' own boxes."""
        c = self.crop_classifier.config
        crops = crop_boxes if crop_boxes is not None else [det["boxes"] for det in detections]
        cropped = [len(b) if not c.max_crops else min(c.max_crops, len(b)) for b in crops]
        # torchvision returns each image's detections best first, so the first ones are its best
        crop = self.crop_classifier(images, [b[:n] for b, n in zip(crops, cropped)]).softmax(1)[:, 1:]
        crop_parts = crop.split(cropped)
        top = min(c.labels_per_region, len(CLASSES))
        renamed, kept, start = [], [], 0
        for det, read in zip(detections, crop_parts):
            end = start + len(det["boxes"])
            probs = _with_uncropped(read, det["labels"] - 1, det["scores"])
            classes = torch.cat([det["labels"][:, None] - 1, probs.topk(top, dim=1).indices], 1)
            rows = torch.arange(len(probs)).repeat_interleave(classes.shape[1])
            label = classes.flatten()
            every_class = det["scores"][:, None] ** (1 - c.crop_weight) * probs ** c.crop_weight
            score = every_class[rows, label]
            keep = score >= self.config.score_threshold
            rows, label, score = rows[keep], label[keep], score[keep]
            keep = batched_nms(det["boxes"][rows], score, label, self.config.nms_threshold)
            keep = keep[:self.config.detections_per_image]  # batched_nms sorts by score
            renamed.append({"boxes": det["boxes"][rows[keep]], "labels": label[keep] + 1, "scores": score[keep],
                            "class_scores": every_class[rows[keep]]})
            kept.append(vectors[start:end][rows[keep]])
            start = end
        return renamed, torch.cat(kept)


def _with_uncropped(probs: Tensor, classes: Tensor, scores: Tensor) -> Tensor:
    """The crop classifier's class probabilities of an image's first detections, and for the detections it did
    not crop a row that keeps the box head's class and score through s^(1-w) p^w: p = s at that class."""
    if len(probs) == len(scores):
        return probs
    rest = probs.new_zeros(len(scores) - len(probs), probs.shape[1])
    rest[torch.arange(len(rest)), classes[len(probs):]] = scores[len(probs):].to(probs)
    return torch.cat([probs, rest])
