"""Second stage: RoIAlign, C5 head, 19-way orientation (0 = not a grasp), box regression, surface."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torchvision.models.detection._utils import BoxCoder, Matcher
from torchvision.ops import box_iou

from hitlgrasp.data.transforms import flip_boxes
from hitlgrasp.models.grasp_detector.config import GraspDetectorConfig
from hitlgrasp.models.grasp_detector.kgpn import positives_inside_k
from hitlgrasp.models.grasp_detector.object_context import ObjectContext
from hitlgrasp.models.threaded_roi_align import roi_align
from hitlgrasp.structures.grasp import NUM_ANGLE_CLASSES, angle_class, angle_from_class
from hitlgrasp.structures.scene import CLASSES

# the orientation class each class becomes in the mirror image (angles change sign; 0 stays "not a grasp")
MIRRORED_CLASS = torch.tensor([0] + [angle_class(-angle_from_class(c)) for c in range(1, NUM_ANGLE_CLASSES)])


def mirror_k(k_boxes: list[Tensor | None], width: int) -> list[Tensor | None]:
    """Each image's grounded box in the mirror image (None stays None)."""
    return [None if k is None else flip_boxes(k[None], width)[0] for k in k_boxes]


def square_context(boxes: Tensor, context: float) -> Tensor:
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2
    half = (boxes[:, 2:] - boxes[:, :2]).max(dim=1, keepdim=True).values * (context / 2)
    return torch.cat([centre - half, centre + half], dim=1)


class GraspRoIHead(nn.Module):
    def __init__(self, c5: nn.Module, in_channels: int, stride: int, config: GraspDetectorConfig):
        super().__init__()
        self.c5, self.scale = c5, 1.0 / stride
        self.roi_size, self.context, self.sampling = config.roi_size, config.roi_context, config.roi_sampling
        self.positives, self.negatives = config.roi_positives, config.roi_negatives
        self.hard_negatives = min(config.roi_hard_negatives, config.roi_negatives)
        self.tiou_threshold = config.tiou_threshold
        self.flip_proposals = config.flip_proposals
        self.matcher = Matcher(config.iou_threshold, config.iou_threshold, allow_low_quality_matches=False)
        self.box_coder = BoxCoder((10.0, 10.0, 5.0, 5.0))
        self.orientation = nn.Linear(c5.out_dim, NUM_ANGLE_CLASSES)
        self.box = nn.Linear(c5.out_dim, 4)
        self.surface = nn.Linear(c5.out_dim, 1) if config.surface_head else None
        classes = len(CLASSES) if config.object_class_loss else 0
        self.object_context = (ObjectContext(in_channels, config.roi_size, c5.out_dim, config.object_context, stride,
                                             classes, config.context_layers, config.class_input)
                               if config.use_k and config.object_context else None)
        self.object_class_loss = config.object_class_loss

    def features(self, fmap: Tensor, proposals: list[Tensor], k_boxes: list[Tensor | None],
                 k_classes: list[int | None] | None = None) -> Tensor:
        """Pool a square around each proposal: its box is unrotated, the grasp may stand at any angle."""
        squares = [square_context(p, self.context) for p in proposals]
        pooled = roi_align(fmap, squares, self.roi_size, spatial_scale=self.scale, sampling_ratio=self.sampling,
                           aligned=True)
        regions = self.c5(pooled)
        if self.object_context is None:
            return regions
        return self.object_context(fmap, regions, proposals, k_boxes, k_classes)

    def sample(self, candidates: list[Tensor], targets: list[dict[str, Tensor]], generator: torch.Generator | None,
               scores: list[Tensor] | None = None):
        """Algorithm 1 for the second stage: 128 positives, 128 negatives per image. ``candidates`` are the
        proposals with the ground truth appended; ``scores``, their ranking scores, pick hard negatives."""
        rois, classes, box_targets, surfaces = [], [], [], []
        for i, (props, target) in enumerate(zip(candidates, targets)):
            gt = target["boxes"]
            if gt.numel() == 0:
                matched = torch.full((len(props),), -1, dtype=torch.long, device=props.device)
            else:
                matched = self.matcher(box_iou(gt, props))
            positive = positives_inside_k(matched >= 0, props, matched, target, self.tiou_threshold)
            pos_idx = torch.nonzero(positive).squeeze(1)
            neg_idx = torch.nonzero(~positive).squeeze(1)
            pos_idx = pos_idx[torch.randperm(len(pos_idx), generator=generator)[: self.positives]]
            neg_idx = self._pick_negatives(neg_idx, scores[i] if scores is not None else None, generator)
            keep = torch.cat([pos_idx, neg_idx])
            gt_idx = matched[pos_idx]
            cls = torch.zeros(len(keep), dtype=torch.long, device=props.device)
            cls[: len(pos_idx)] = target["classes"][gt_idx]
            rois.append(props[keep])
            classes.append(cls)
            box_targets.append(self.box_coder.encode_single(gt[gt_idx], props[pos_idx]) if len(pos_idx)
                               else props.new_zeros(0, 4))
            surfaces.append(target["surface"][gt_idx])
        return rois, classes, box_targets, surfaces

    def _pick_negatives(self, negatives: Tensor, scores: Tensor | None, generator: torch.Generator | None) -> Tensor:
        """The ``hard_negatives`` best-scoring negatives (what the top-1 ranking would wrongly pick first),
        then random ones up to the quota."""
        shuffled = negatives[torch.randperm(len(negatives), generator=generator)]
        if scores is None or not self.hard_negatives:
            return shuffled[: self.negatives]
        hard = negatives[scores[negatives].argsort(descending=True)[: self.hard_negatives]]
        rest = shuffled[~torch.isin(shuffled, hard)][: self.negatives - len(hard)]
        return torch.cat([hard, rest])

    def loss(self, fmap: Tensor, proposals: list[Tensor], targets: list[dict[str, Tensor]],
             generator: torch.Generator | None = None) -> dict[str, Tensor]:
        candidates = [torch.cat([p.detach(), t["boxes"]]) for p, t in zip(proposals, targets)]
        ks = [t.get("k") for t in targets]
        named = [None if t.get("k_class_input") is None else int(t["k_class_input"]) for t in targets]
        scores = None
        if self.hard_negatives:
            with torch.no_grad():
                probs, surface, _ = self._outputs(fmap.detach(), candidates, ks, named)
                ranking = self._confidences(probs, surface)["score"]
            scores = list(ranking.split([len(c) for c in candidates]))
        rois, classes, box_targets, surfaces = self.sample(candidates, targets, generator, scores)
        feats = self.features(fmap, rois, ks, named)
        cls = torch.cat(classes)
        logits = self.orientation(feats)
        losses = {"loss_orientation": F.cross_entropy(logits, cls)}
        positive = cls > 0
        n_pos = max(int(positive.sum()), 1)
        deltas = self.box(feats)[positive]
        losses["loss_grasp_box"] = F.smooth_l1_loss(deltas, torch.cat(box_targets), beta=1 / 9,
                                                    reduction="sum") / n_pos
        if self.object_context is not None and self.object_class_loss:
            k_classes = [t.get("k_class") for t in targets]
            losses["loss_object_class"] = self.object_class_loss * self.object_context.class_loss(fmap, ks, k_classes)
        if self.surface is not None:
            surface_logits = self.surface(feats)[positive].squeeze(1)
            target = torch.cat(surfaces)
            losses["loss_surface"] = (F.binary_cross_entropy_with_logits(surface_logits, target, reduction="sum")
                                      / n_pos)
        return losses

    def predict(self, fmap: Tensor, proposals: list[Tensor], k_boxes: list[Tensor | None],
                mirrored: Tensor | None = None, width: int = 0,
                k_classes: list[int | None] | None = None) -> list[dict[str, Tensor]]:
        """Per image: boxes, angle classes, grasp confidence, surface confidence and the ranking score.
        ``mirrored``, the feature map of the mirror images (``width`` pixels wide), averages each region's
        outputs over both views (test-time flip: training flips images too, so both views are familiar).
        ``k_classes``: each k's class index, for a model with the class input (None: not named)."""
        probs, surface, boxes = self._outputs(fmap, proposals, k_boxes, k_classes)
        sizes = [len(p) for p in proposals]
        if mirrored is not None:
            rows = self._flip_rows(probs, surface, sizes)
            m_probs, m_surface, m_boxes = self._outputs(
                mirrored, [flip_boxes(p[r], width) for p, r in zip(proposals, rows)], mirror_k(k_boxes, width),
                k_classes)
            at = torch.cat([r + sum(sizes[:i]) for i, r in enumerate(rows)])  # the same rows among all images'
            probs, boxes = probs.clone(), boxes.clone()
            probs[at] = (probs[at] + m_probs[:, MIRRORED_CLASS.to(probs.device)]) / 2
            boxes[at] = (boxes[at] + flip_boxes(m_boxes, width)) / 2
            if surface is not None:
                surface = surface.clone()
                surface[at] = (surface[at] + m_surface) / 2
        conf = self._confidences(probs, surface)
        conf["boxes"] = boxes
        per_image = {name: values.split(sizes) for name, values in conf.items()}
        return [{name: parts[i] for name, parts in per_image.items()} for i in range(len(proposals))]

    def _flip_rows(self, probs: Tensor, surface: Tensor | None, sizes: list[int]) -> list[Tensor]:
        """Per image, the rows (within its proposals) that the flip scores again: its ``flip_proposals`` best
        by the image's own outputs, or all of them in order (``flip_proposals`` 0)."""
        if not self.flip_proposals:
            return [torch.arange(size, device=probs.device) for size in sizes]
        scores = self._confidences(probs, surface)["score"].split(sizes)
        return [s.topk(min(self.flip_proposals, len(s))).indices for s in scores]

    def _outputs(self, fmap: Tensor, proposals: list[Tensor], k_boxes: list[Tensor | None],
                 k_classes: list[int | None] | None = None) -> tuple[Tensor, Tensor | None, Tensor]:
        """Orientation probabilities (19 per region), surface probability (None without the head), boxes."""
        feats = self.features(fmap, proposals, k_boxes, k_classes)
        probs = F.softmax(self.orientation(feats), dim=1)
        surface = torch.sigmoid(self.surface(feats).squeeze(1)) if self.surface is not None else None
        return probs, surface, self.box_coder.decode_single(self.box(feats), torch.cat(proposals))

    @staticmethod
    def _confidences(probs: Tensor, surface: Tensor | None) -> dict[str, Tensor]:
        """Angle class, grasp and surface confidence, and the ranking score: their mean, as the paper ranks."""
        angle_prob, angle_cls = probs[:, 1:].max(dim=1)
        grasp_conf = 1.0 - probs[:, 0]
        score = (grasp_conf + surface) / 2 if surface is not None else grasp_conf
        surface = surface if surface is not None else torch.ones_like(grasp_conf)
        return {"classes": angle_cls + 1, "angle_prob": angle_prob, "grasp_conf": grasp_conf,
                "surface_conf": surface, "score": score}
