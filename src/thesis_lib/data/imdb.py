"""IMDB movie-review sentiment (thesis §6.4.6): a review in, positive or negative out.

The real data is the Large Movie Review Dataset folder ``aclImdb/`` with 25,000 labelled
reviews in each of ``train/`` and ``test/``, one review per ``<id>_<rating>.txt`` file under
``pos/`` or ``neg/`` (the unlabelled ``train/unsup/`` is ignored). The thesis pools the
50,000 and re-splits them 25,000 / 10,000 / 15,000 (train / val / test), balanced between
the classes: ``split_thesis``.

Text becomes ids in three steps: ``tokenize`` (lower case, words and numbers, keeping
in-word apostrophes; the ``<br />`` tags of the files are dropped), ``build_vocab`` (the most
frequent training words, ``<pad>`` = 0 and ``<unk>`` = 1), and ``encode`` to a fixed length.
By default ``encode`` pads on the left and, for a review that is too long, keeps its last
``max_len`` tokens: a classifier that reads the last time step then sees real words there,
and a review's closing lines are where its verdict usually sits (Keras' convention).

No package registry ships IMDB, and the dataset host is unreachable offline, so
``load_or_standin`` falls back to ``synthetic_sentiment``, a clearly labelled stand-in with the
same shapes whose label is a counting rule over two hidden token sets (see its docstring).
"""

from __future__ import annotations

import re
import tarfile
import tempfile
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from thesis_lib.data._common import (
    CACHE_DIR,
    URL_TIMEOUT,
    FetchError,
    download,
    shown,
    tried_message,
)

PAD, UNK = "<pad>", "<unk>"
PAD_ID, UNK_ID = 0, 1
#: Thesis §6.4.6 sizes of the re-split pool.
THESIS_SIZES = {"train": 25_000, "val": 10_000, "test": 15_000}
#: Our choices (the thesis does not state them).
MAX_LEN, MAX_VOCAB, MIN_FREQ = 200, 20_000, 2
SPLIT_SEED = 0
URL = "https://ai.stanford.edu/~amaas/data/sentiment/aclImdb_v1.tar.gz"

_TOKEN = re.compile(r"[a-z0-9]+(?:'[a-z]+)*")
_BREAK = re.compile(r"<br\s*/?>", re.IGNORECASE)

Texts = list[str]
Labelled = tuple[Texts, np.ndarray]


def tokenize(text: str) -> list[str]:
    """Lower-case word tokens: ``"Didn't <br />like it!"`` -> ``["didn't", "like", "it"]``."""
    return _TOKEN.findall(_BREAK.sub(" ", text).lower())


def find_aclimdb(root: str | Path) -> Path | None:
    """``root`` itself or ``root/aclImdb`` when it has the real layout, else None."""
    root = Path(root)
    for cand in (root, root / "aclImdb"):
        if all((cand / s / c).is_dir() for s in ("train", "test") for c in ("pos", "neg")):
            return cand
    return None


def _review_key(path: Path) -> tuple[int, str]:
    stem = path.stem.split("_")[0]
    return (int(stem), path.name) if stem.isdigit() else (-1, path.name)


def load_aclimdb(root: str | Path) -> dict[str, Labelled]:
    """``{"train": (texts, labels), "test": (texts, labels)}`` from an aclImdb folder
    (``root`` is the folder or its parent). Labels int64: 1 positive, 0 negative; negative
    reviews first, each class in the order of the file ids."""
    folder = find_aclimdb(root)
    if folder is None:
        raise FileNotFoundError(
            f"no aclImdb folder (train/pos, train/neg, test/pos, test/neg) in "
            f"{shown(Path(root))}. Fix: unpack aclImdb_v1.tar.gz there, or run "
            "`python -m thesis_lib.data fetch imdb` where a network exists")
    out = {}
    for split in ("train", "test"):
        texts, labels = [], []
        for label, cls in ((0, "neg"), (1, "pos")):
            for path in sorted((folder / split / cls).glob("*.txt"), key=_review_key):
                texts.append(path.read_text(encoding="utf-8", errors="replace"))
                labels.append(label)
        out[split] = (texts, np.asarray(labels, dtype=np.int64))
    return out


def build_vocab(texts: Iterable[str], max_size: int = MAX_VOCAB,
                min_freq: int = MIN_FREQ) -> dict[str, int]:
    """Word -> id for the ``max_size - 2`` most frequent words seen at least ``min_freq``
    times (ties broken alphabetically, so the result does not depend on text order);
    ``<pad>`` = 0, ``<unk>`` = 1, ``max_size`` counts both."""
    if max_size < 2:
        raise ValueError(f"max_size must be >= 2 (room for {PAD} and {UNK}), got {max_size}")
    counts = Counter(tok for text in texts for tok in tokenize(text))
    words = sorted((w for w, c in counts.items() if c >= min_freq and w not in (PAD, UNK)),
                   key=lambda w: (-counts[w], w))
    vocab = {PAD: PAD_ID, UNK: UNK_ID}
    for w in words[: max_size - 2]:
        vocab[w] = len(vocab)
    return vocab


def encode(texts: Iterable[str], vocab: dict[str, int], max_len: int = MAX_LEN, *,
           padding: Literal["pre", "post"] = "pre",
           truncating: Literal["pre", "post"] = "pre") -> np.ndarray:
    """int64 [N, max_len] ids; unknown words -> ``<unk>``. ``padding="pre"`` puts ``<pad>``
    on the left; ``truncating="pre"`` drops a long review's first tokens (keeps its end)."""
    if max_len < 1:
        raise ValueError(f"max_len must be >= 1, got {max_len}")
    if padding not in ("pre", "post") or truncating not in ("pre", "post"):
        raise ValueError("padding and truncating take 'pre' or 'post'")
    rows = []
    for text in texts:
        ids = [vocab.get(tok, UNK_ID) for tok in tokenize(text)]
        ids = ids[-max_len:] if truncating == "pre" else ids[:max_len]
        row = np.full(max_len, PAD_ID, dtype=np.int64)
        if ids:
            if padding == "pre":
                row[max_len - len(ids):] = ids
            else:
                row[: len(ids)] = ids
        rows.append(row)
    return np.stack(rows) if rows else np.zeros((0, max_len), dtype=np.int64)


def split_thesis(data: dict[str, Labelled], seed: int = SPLIT_SEED,
                 sizes: dict[str, int] | None = None) -> dict[str, Labelled]:
    """Pool every review of ``data`` and deal them into class-balanced splits (thesis
    sizes by default: 25k / 10k / 15k), each split in a seeded random order."""
    sizes = dict(THESIS_SIZES if sizes is None else sizes)
    texts = [t for split in data.values() for t in split[0]]
    labels = np.concatenate([split[1] for split in data.values()]).astype(np.int64)
    rng = np.random.default_rng(seed)
    pools = {c: rng.permutation(np.flatnonzero(labels == c)) for c in (0, 1)}
    for name, n in sizes.items():
        if n < 0 or n % 2:
            raise ValueError(f"split {name!r} size {n} must be even and >= 0 (half per class)")
    need = sum(sizes.values()) // 2
    if any(len(p) < need for p in pools.values()):
        raise ValueError(f"splits {sizes} need {need} reviews of each class; the data has "
                         f"{len(pools[0])} negative and {len(pools[1])} positive")
    out, start = {}, 0
    for name, n in sizes.items():
        half = n // 2
        take = np.concatenate([pools[0][start:start + half], pools[1][start:start + half]])
        take = rng.permutation(take)
        out[name] = ([texts[i] for i in take], labels[take])
        start += half
    return out


def sentiment_token_sets(vocab_size: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The stand-in's hidden (positive, negative) token ids: disjoint, each about a tenth of
    the non-special ids, drawn with ``seed``."""
    if vocab_size < 5:
        raise ValueError(f"vocab_size must be >= 5 (pad, unk, one positive, one negative and "
                         f"one neutral token), got {vocab_size}")
    k = max(1, (vocab_size - 2) // 10)
    ids = np.random.default_rng([seed, 1]).permutation(np.arange(2, vocab_size))
    return np.sort(ids[:k]), np.sort(ids[k:2 * k])


def synthetic_sentiment(n: int, seq_len: int, vocab_size: int, seed: int, *,
                        stream: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A synthetic STAND-IN for IMDB, not review data: (x int64 [n, seq_len], y int64 [n]).

    Each sequence has a random length between ``seq_len // 2`` and ``seq_len`` (left-padded
    with ``<pad>`` like ``encode``). Its tokens are neutral words except for an odd number
    m (1 to 15, at random positions) of sentiment words from the hidden positive and negative
    sets of ``sentiment_token_sets``; the label is 1 when positive words outnumber negative
    ones. The count split is binomial, so the margin is often a single word: a model must find
    the two sets and compare counts over the whole sequence. Labels are exactly balanced
    (``n // 2`` positives). ``seed`` fixes the task (the token sets); ``stream`` picks
    independent samples of the same task, e.g. one per split.
    """
    if n < 1 or seq_len < 1:
        raise ValueError(f"n and seq_len must be >= 1, got n={n}, seq_len={seq_len}")
    pos, neg = sentiment_token_sets(vocab_size, seed)
    neutral = np.setdiff1d(np.arange(2, vocab_size), np.concatenate([pos, neg]))
    rng = np.random.default_rng([seed, 2, stream])
    y = rng.permutation(np.arange(n) < n // 2).astype(np.int64)
    lengths = rng.integers(max(1, seq_len // 2), seq_len + 1, size=n)
    max_m = np.minimum(15, lengths - (lengths % 2 == 0))  # largest odd count that fits
    m = 2 * rng.integers(0, (max_m + 1) // 2) + 1
    a = rng.binomial(m, 0.5)  # positive words; m is odd, so never a tie
    a = np.where((a > m - a) != y.astype(bool), m - a, a)
    real = np.arange(seq_len)[None, :] >= (seq_len - lengths)[:, None]
    # Rank the real positions in random order: the m lowest carry sentiment, a of them positive.
    rank = np.argsort(np.argsort(np.where(real, rng.random((n, seq_len)), 2.0), axis=1), axis=1)
    x = np.where(real, rng.choice(neutral, size=(n, seq_len)), PAD_ID).astype(np.int64)
    is_pos = rank < a[:, None]
    is_neg = (rank >= a[:, None]) & (rank < m[:, None])
    x[is_pos] = rng.choice(pos, size=int(is_pos.sum()))
    x[is_neg] = rng.choice(neg, size=int(is_neg.sum()))
    return x, y


class SentimentData(NamedTuple):
    """Encoded splits ready for a classifier, and which data they are."""

    splits: dict[str, tuple[np.ndarray, np.ndarray]]  # name -> (ids [N, L], labels [N])
    vocab_size: int
    source: str  # "aclImdb" or "synthetic stand-in (...)"


def load_or_standin(root: str | Path | None = None, *, max_len: int = MAX_LEN,
                    max_vocab: int = MAX_VOCAB, min_freq: int = MIN_FREQ,
                    seed: int = SPLIT_SEED, sizes: dict[str, int] | None = None,
                    standin_vocab: int = 2_000) -> SentimentData:
    """The thesis split of the real reviews when an aclImdb folder is in ``root`` (default
    ``data/cache``), the vocabulary built on its train split; otherwise the synthetic
    stand-in at the same sizes. ``source`` says which was returned."""
    root = Path(root) if root is not None else CACHE_DIR
    sizes = dict(THESIS_SIZES if sizes is None else sizes)
    if find_aclimdb(root) is not None:
        splits = split_thesis(load_aclimdb(root), seed=seed, sizes=sizes)
        vocab = build_vocab(splits["train"][0], max_vocab, min_freq)
        encoded = {k: (encode(t, vocab, max_len), y) for k, (t, y) in splits.items()}
        return SentimentData(encoded, len(vocab), "aclImdb")
    encoded = {k: synthetic_sentiment(n, max_len, standin_vocab, seed, stream=j)
               for j, (k, n) in enumerate(sizes.items())}
    return SentimentData(encoded, standin_vocab,
                         f"synthetic stand-in (no aclImdb in {shown(root)})")


def fetch(root: str | Path | None = None, timeout: float = URL_TIMEOUT) -> Path:
    """Download and unpack aclImdb into ``root`` (default ``data/cache``) where a network
    exists; returns the folder at once when it is already there."""
    root = Path(root) if root is not None else CACHE_DIR
    found = find_aclimdb(root)
    if found is not None:
        return found
    with tempfile.TemporaryDirectory(prefix="thesis-imdb-") as tmp:
        try:
            archive = download(URL, Path(tmp) / "aclImdb_v1.tar.gz", timeout)
            with tarfile.open(archive) as tar:
                tar.extractall(root, filter="data")
        except (OSError, tarfile.TarError) as e:
            reason = str(getattr(e, "reason", e))
            raise FetchError(tried_message("imdb", [(URL, reason), (
                "package registries", "none ships IMDB")], (
                f"unpack aclImdb_v1.tar.gz so that {shown(root)}/aclImdb/train/pos exists; "
                "offline, notebooks use the synthetic stand-in and say so"))) from None
    found = find_aclimdb(root)
    if found is None:
        raise FetchError(f"{URL} unpacked, but no aclImdb layout appeared in {shown(root)}")
    return found
