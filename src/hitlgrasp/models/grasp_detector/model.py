"""The grasp detector: C4 backbone -> (K-)GPN -> RoIAlign -> C5 -> orientation, box, surface."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn
from torchvision.models.detection.image_list import ImageList
from torchvision.ops import nms

from hitlgrasp.models.fast_inference import FastInference
from hitlgrasp.models.grasp_detector.backbone import build_backbone
from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig
from hitlgrasp.models.grasp_detector.kgpn import KnowledgeFusion, build_kgpn
from hitlgrasp.models.grasp_detector.roi_head import GraspRoIHead, mirror_k
from hitlgrasp.structures.grasp import Grasp, angle_from_class

IMAGE_MEAN = (0.485, 0.456, 0.406)
IMAGE_STD = (0.229, 0.224, 0.225)


@dataclass(frozen=True)
class GraspPrediction:
    grasp: Grasp
    score: float
    grasp_conf: float
    surface_conf: float


class GraspDetector(nn.Module):
    """K-GPN when ``config.use_k``; End2End MultiGrasp (no k) otherwise."""

    def __init__(self, config: GraspDetectorConfig):
        super().__init__()
        self.config = config
        c4, c5 = build_backbone(config.backbone, config.channels, config.roi_size, config.head_dim,
                                config.backbone_weights)
        self.c4 = c4
        self._c4 = FastInference(c4)  # folded and channels-last when not training
        self.fusion = KnowledgeFusion(c4.out_channels, config.use_k)  # keeps the channel count for C5
        self.rpn = build_kgpn(self.fusion.out_channels, config.anchor_sizes, config.anchor_ratios,
                              config.rpn_batch_per_image,
                              {"training": config.rpn_pre_nms_train, "testing": config.rpn_pre_nms_test},
                              {"training": config.rpn_post_nms_train, "testing": config.rpn_post_nms_test},
                              config.rpn_nms, config.iou_threshold, config.tiou_threshold)
        self.roi_head = GraspRoIHead(c5, c4.out_channels, c4.stride, config)
        self.register_buffer("mean", torch.tensor(IMAGE_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGE_STD).view(1, 3, 1, 1), persistent=False)

    def added_keys(self) -> set[str]:
        """Weights a file trained before this model's options may lack, all zero at the start: training on from
        such a file (``train.init_from``) starts from what it does."""
        context = self.roi_head.object_context
        if context is None or context.class_embedding is None:
            return set()
        return {"roi_head.object_context.class_embedding.weight"}

    def _features(self, images: Tensor, k_boxes: list[Tensor | None]) -> tuple[ImageList, Tensor]:
        z = self._c4((images - self.mean) / self.std)
        size = (images.shape[3], images.shape[2])
        fused = self.fusion(z, k_boxes, self.c4.stride, size)
        image_list = ImageList(images, [(images.shape[2], images.shape[3])] * images.shape[0])
        return image_list, fused

    def _k(self, k_boxes: list[Tensor | None] | None, batch: int) -> list[Tensor | None]:
        if not self.config.use_k or k_boxes is None:
            return [None] * batch
        return list(k_boxes)

    def loss(self, images: Tensor, targets: list[dict[str, Tensor]], k_boxes: list[Tensor | None] | None = None,
             generator: torch.Generator | None = None) -> dict[str, Tensor]:
        """L_p + L_g + L_s as a dict of terms (the trainer sums them)."""
        k_list = self._k(k_boxes, len(images))
        rpn_targets = []
        for target, k in zip(targets, k_list):
            entry = dict(target)
            if k is not None:
                entry["k"] = k
            else:
                entry.pop("k", None)
                entry.pop("k_truth", None)
            rpn_targets.append(entry)
        image_list, fused = self._features(images, k_list)
        self.rpn.train()
        proposals, rpn_losses = self.rpn(image_list, {"0": fused}, rpn_targets)
        losses = {"loss_proposal_cls": rpn_losses["loss_objectness"],
                  "loss_proposal_box": rpn_losses["loss_rpn_box_reg"]}
        losses.update(self.roi_head.loss(fused, proposals, rpn_targets, generator))
        return losses

    def forward(self, images: Tensor, targets: list[dict[str, Tensor]], k_boxes: list[Tensor | None] | None = None,
                generator: torch.Generator | None = None) -> dict[str, Tensor]:
        """Training forward (what DistributedDataParallel calls): the loss terms."""
        return self.loss(images, targets, k_boxes, generator)

    @torch.no_grad()
    def image_features(self, images: Tensor) -> Tensor:
        """The backbone's C4 map through the image's half of the fusion conv, before k is fused in: all that
        a re-plan with another k can reuse (:meth:`KnowledgeFusion.visual_part`)."""
        return self.fusion.visual_part(self._c4((images - self.mean) / self.std))

    @torch.no_grad()
    def predict_from_features(self, visual: Tensor, image_size: tuple[int, int],
                              k_boxes: list[Tensor | None] | None = None, top: int | None = None,
                              mirrored_visual: Tensor | None = None,
                              k_classes: list[int | None] | None = None) -> list[list[GraspPrediction]]:
        """:meth:`predict` from :meth:`image_features` of images of ``image_size`` (height, width): a
        correction's re-plan costs k's part of the fusion and the two heads, not the backbone. With
        ``mirrored_visual``, the features of the mirror images, it is :meth:`predict`'s ``flip_test``."""
        k_list = self._k(k_boxes, len(visual))
        height, width = image_size
        fused = self.fusion.with_k(visual, k_list, self.c4.stride, (width, height))
        mirrored = (None if mirrored_visual is None else
                    self.fusion.with_k(mirrored_visual, mirror_k(k_list, width), self.c4.stride, (width, height)))
        image_list = ImageList(visual.new_zeros(len(visual), 3, height, width), [(height, width)] * len(visual))
        return self._ranked(image_list, fused, k_list, mirrored, width, top, k_classes)

    @torch.no_grad()
    def predict(self, images: Tensor, k_boxes: list[Tensor | None] | None = None, top: int | None = None,
                flip_test: bool = False, k_classes: list[int | None] | None = None) -> list[list[GraspPrediction]]:
        """Ranked grasps per image, best first (score = mean of grasp and surface confidence). ``flip_test``
        averages each region over the image and its mirror image (twice the second stage's work).
        ``k_classes``: each k's class index in ``CLASSES`` (None: not named), read with ``model.class_input``."""
        if not flip_test:
            return self.predict_from_features(self.image_features(images), tuple(images.shape[2:]), k_boxes, top,
                                              k_classes=k_classes)
        k_list = self._k(k_boxes, len(images))
        width = images.shape[3]
        # one backbone pass over both views; proposals come from the image itself
        _, both = self._features(torch.cat([images, images.flip(3)]), k_list + mirror_k(k_list, width))
        fused, mirrored = both[: len(images)], both[len(images):]
        image_list = ImageList(images, [(images.shape[2], width)] * len(images))
        return self._ranked(image_list, fused, k_list, mirrored, width, top, k_classes)

    def _ranked(self, image_list: ImageList, fused: Tensor, k_list: list[Tensor | None], mirrored: Tensor | None,
                width: int, top: int | None, k_classes: list[int | None] | None = None) -> list[list[GraspPrediction]]:
        was_training = self.rpn.training
        self.rpn.eval()
        proposals, _ = self.rpn(image_list, {"0": fused})
        self.rpn.train(was_training)
        results = []
        top = top or self.config.detections_per_image
        for out in self.roi_head.predict(fused, proposals, k_list, mirrored, width, k_classes):
            keep = nms(out["boxes"], out["score"], self.config.output_nms)[:top]
            ranked = []
            for i in keep.tolist():
                x1, y1, x2, y2 = out["boxes"][i].tolist()
                if x2 - x1 < 1 or y2 - y1 < 1:
                    continue
                grasp = Grasp.from_axis_aligned((x1, y1, x2, y2), angle_from_class(int(out["classes"][i])))
                ranked.append(GraspPrediction(grasp, float(out["score"][i]), float(out["grasp_conf"][i]),
                                              float(out["surface_conf"][i])))
            results.append(ranked)
        return results
