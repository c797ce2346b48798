# Where the harness finds datasets. --data-root and $ROADTRACK_DATA take precedence.
# A relative path is relative to this file.
data_root: ../data
datasets:
  traf:
    fps: 30   # the TRAF files carry no frame rate; the paper's videos run at 30 fps
# Detection and feature cache (content-addressed); --cache-dir and $ROADTRACK_CACHE win.
cache_dir: ../results/cache
