"""The devkit-exact scorer: preprocessing, IoU, one module per metric family, score tables."""
