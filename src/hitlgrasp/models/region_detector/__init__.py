"""Region detector: torchvision Faster R-CNN over a compact Darknet with a feature pyramid."""
