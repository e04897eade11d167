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
from torchvision.ops import MultiScaleRoIAlign

from hitlgrasp.models.darknet import build_visual
from hitlgrasp.models.dense_classes import dense_class_heads, dense_class_loss
from hitlgrasp.models.region_detector.config import RegionDetectorConfig
from hitlgrasp.structures.scene import CLASSES

IMAGE_MEAN = (0.485, 0.456, 0.406)
IMAGE_STD = (0.229, 0.224, 0.225)
LEVELS = ("8", "16", "32")


@dataclass
class Regions:
    """One image's detections, best first, in the pixels of the image given: ``boxes`` (N, 4) x1 y1 x2 y2,
    ``labels`` (N,) class ids into CLASSES, ``scores`` (N,), ``features`` (N, feature_dim)."""

    boxes: Tensor
    labels: Tensor
    scores: Tensor
    features: Tensor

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
        pool = MultiScaleRoIAlign(featmap_names=list(LEVELS), output_size=7, sampling_ratio=2)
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
        # training only: every pyramid cell's class, taught by segmentation maps (see dense_classes)
        self.dense_classes = (dense_class_heads(dict.fromkeys((int(level) for level in LEVELS), config.pyramid))
                              if config.dense_class_head else None)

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
        d = self.detector
        sizes = [tuple(image.shape[-2:]) for image in images]
        batch, _ = d.transform(list(images))
        features = d.backbone(batch.tensors)
        proposals, _ = d.rpn(batch, features)
        detections, _ = d.roi_heads(features, proposals, batch.image_sizes)
        pooled = d.roi_heads.box_roi_pool(features, [det["boxes"] for det in detections], batch.image_sizes)
        vectors = d.roi_heads.box_head(pooled).split([len(det["boxes"]) for det in detections])
        detections = d.transform.postprocess(detections, batch.image_sizes, sizes)
        return [Regions(det["boxes"], det["labels"] - 1, det["scores"], vec)
                for det, vec in zip(detections, vectors)]
