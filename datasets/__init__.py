"""Dataset adapters: files on disk to sequences (meta, gt, detections, frames)."""
