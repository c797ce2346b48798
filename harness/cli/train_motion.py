"""`harness train-motion`: train the `learned` motion model's correction network on train
sequences, early-stopped on validation ones (docs/learned.md)."""

from __future__ import annotations

import argparse

from roadtrack.harness.cli import options

DEFAULT_TRAIN_DIR = "results/train"  # harness/learn/train.py's; not imported here (torch)


def _whole(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {low}, got {text!r}")
        return value
    return parse


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train-motion", help="train the learned motion model (a correction to constvel-fit) on "
        "gt of train sequences, early-stopped on validation sequences; write its weights npz",
        description="Train the `learned` motion model's network (trackers/motion/learned.py) "
        "on the gt of --train-sequences, keep the epoch with the lowest loss on "
        "--val-sequences (epoch 0: the untrained network, i.e. constvel-fit), and write the "
        "weights to --out with their provenance. Loss: mean error in box heights at each "
        "horizon of a constant-velocity rollout of the predicted velocity. Writes "
        "<train dir>/<dataset>-<hash>/ (train.json, curve.png).")
    p.add_argument("--dataset", required=True, help="dataset name (harness datasets list)")
    p.add_argument("--train-sequences", required=True, type=options.csv_list, metavar="A,B",
                   help="train on these (train split sequences with gt)")
    p.add_argument("--val-sequences", required=True, type=options.csv_list, metavar="C,D",
                   help="early stopping on these (never trained on; none may be a train one)")
    p.add_argument("--out", required=True, metavar="MODEL.npz", help="the weights file to "
                   "write; use it with --motion learned --motion-param learned.weights=FILE")
    p.add_argument("--horizons", default="1", metavar="1,10,30",
                   help="horizons k of the loss, frames (default 1: a model trained on longer "
                   "constant-velocity rollouts runs away when called every frame on its own "
                   "predictions, docs/learned.md)")
    p.add_argument("--epochs", type=_whole(0), default=60, help="at most this many (default "
                   "60; early stopping may end sooner)")
    p.add_argument("--patience", type=_whole(1), default=8, help="stop after this many epochs "
                   "without a better validation loss (default 8)")
    p.add_argument("--seed", type=_whole(0), default=0, help="initial weights and batch order "
                   "(default 0): the same command and seed give the same weights on the CPU")
    p.add_argument("--window", type=_whole(2), help="frames of the constvel-fit baseline the "
                   "network corrects (default 8)")
    p.add_argument("--history", type=_whole(2), help="frames of own history in the features "
                   "(default 10)")
    p.add_argument("--neighbours", type=_whole(0), help="nearest neighbours in the features "
                   "(default 8)")
    p.add_argument("--radius", type=options.positive_float, help="neighbours' reach, in the "
                   "agent's box heights (default 8)")
    p.add_argument("--stride", type=_whole(1), default=2, help="frames between origins of "
                   "samples (default 2)")
    p.add_argument("--hidden", type=_whole(1), default=32, help="width of the neighbour MLP "
                   "(default 32)")
    p.add_argument("--head", type=_whole(1), default=64, help="width of the head MLP (default "
                   "64)")
    p.add_argument("--lr", type=options.positive_float, default=1e-3, help="Adam's learning "
                   "rate (default 1e-3)")
    p.add_argument("--batch", type=_whole(1), default=512, help="samples per step (default "
                   "512)")
    p.add_argument("--device", choices=("cpu", "cuda"), default="cpu", help="where to train "
                   "(default cpu; cuda is deterministic per GPU, not equal to the CPU's)")
    p.add_argument("--fps", type=options.positive_float, help="frame rate where the files "
                   "have none (TRAF)")
    p.add_argument("--train-dir", default=DEFAULT_TRAIN_DIR, help="folder the run folders go "
                   f"under (default {DEFAULT_TRAIN_DIR})")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    options.add_data(p)
    options.add_json(p, "the result (as train.json)")
    p.set_defaults(func=cmd_train_motion)


def cmd_train_motion(args: argparse.Namespace) -> int:
    from roadtrack.harness.learn.train import format_curve, train_motion

    summary = train_motion(
        args.dataset, args.train_sequences, args.val_sequences, args.out,
        horizons=args.horizons, epochs=args.epochs, seed=args.seed, window=args.window,
        history=args.history, neighbours=args.neighbours, radius=args.radius,
        stride=args.stride, hidden=args.hidden, head=args.head, lr=args.lr, batch=args.batch,
        patience=args.patience, config=args.config, data_root=args.data_root, fps=args.fps,
        json_path=args.json, train_dir=args.train_dir, progress=not args.no_progress,
        device=args.device)
    print()
    print(format_curve(summary))
    print(f"\nwrote {summary['weights']} (fingerprint {summary['fingerprint']}) and "
          f"{summary['folder']}/train.json, curve.png; use it with --motion learned "
          f"--motion-param learned.weights={summary['weights']}")
    return 0
