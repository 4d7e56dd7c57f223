"""The motion language model: a decoder-only transformer over one text + motion vocabulary.

MotionGPT-style: text tokens and motion tokens (the tokenizer's codes) share one vocabulary and
one next-token objective. A training sequence is ``<bos> text… <som> m_1 … m_n <eom>``; the loss
is the next-token cross-entropy of the motion part (codes and the end token), so the model learns
p(motion | description). Descriptions come from the keyword and templated phrasings
(:data:`KEYWORD_PHRASES`: "a person is running", "jog forward", ...), so free text near a keyword
works; text with no word of any keyword's phrases is refused with :class:`UnknownTextError`,
which names the vocabulary.

Sampling (:func:`sample_codes`): temperature and top-k over the motion tokens and ``<eom>``; the
length comes from the end token, at least ``min_tokens`` and at most ``max_tokens`` codes.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from e2h.errors import E2HInputError

SPECIALS = ("<pad>", "<bos>", "<som>", "<eom>")
PAD, BOS, SOM, EOM = range(len(SPECIALS))

# Per keyword: gerund phrases (used after "a person is", ...) and imperative phrases (alone).
KEYWORD_PHRASES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "running": (("running", "jogging", "running forward", "jogging forward", "sprinting"),
                ("run", "jog forward", "run forward", "sprint")),
    "jumping": (("jumping", "jumping up", "leaping", "jumping in place"),
                ("jump", "jump up", "leap")),
    "dancing": (("dancing", "dancing happily", "grooving", "dancing around"),
                ("dance", "groove")),
    "battle": (("fighting", "boxing", "sparring", "battling"),
               ("battle", "fight", "box", "spar")),
    "cowboy": (("riding like a cowboy", "swinging a lasso", "riding a horse"),
               ("cowboy", "ride like a cowboy", "swing a lasso")),
    "walking": (("walking", "walking forward", "strolling", "walking slowly"),
                ("walk", "walk forward", "stroll")),
    "waving": (("waving", "waving a hand", "waving hello", "waving goodbye"),
               ("wave", "wave hello", "wave a hand")),
    "kicking": (("kicking", "kicking forward", "kicking high"),
                ("kick", "kick forward", "kick high")),
    "squatting": (("squatting", "squatting down", "squatting deeply", "crouching"),
                  ("squat", "squat down", "crouch")),
    "turning": (("turning", "turning around", "turning left", "rotating in place"),
                ("turn", "turn around", "turn left")),
    "sitting": (("sitting down", "sitting", "sitting on a chair"),
                ("sit", "sit down", "sit on a chair")),
    "clapping": (("clapping", "clapping hands", "applauding"),
                 ("clap", "clap hands", "applaud")),
    "punching": (("punching", "punching hard", "punching forward"),
                 ("punch", "punch forward", "jab")),
    "throwing": (("throwing", "throwing a ball", "pitching"),
                 ("throw", "throw a ball", "pitch")),
    "crawling": (("crawling", "crawling on hands and knees", "crawling forward"),
                 ("crawl", "crawl forward")),
    "climbing": (("climbing", "climbing a ladder", "climbing up"),
                 ("climb", "climb a ladder", "climb up")),
    "swimming": (("swimming", "swimming in a pool", "swimming freestyle"),
                 ("swim", "swim freestyle")),
    "bowing": (("bowing", "bowing down", "bowing politely"),
               ("bow", "bow down")),
    "stretching": (("stretching", "stretching arms", "stretching overhead"),
                   ("stretch", "stretch arms")),
    "skipping": (("skipping", "skipping forward", "skipping happily"),
                 ("skip", "skip forward")),
    "hopping": (("hopping", "hopping on one leg", "hopping forward"),
                ("hop", "hop on one leg")),
    "marching": (("marching", "marching in place", "stepping with high knees"),
                 ("march", "march in place")),
    "spinning": (("spinning", "spinning around", "twirling"),
                 ("spin", "spin around", "twirl")),
    "lunging": (("lunging", "lunging forward", "lunging deeply"),
                ("lunge", "lunge forward")),
}
PREFIXES = ("", "a person is ", "someone is ", "the person is ", "a man is ", "a woman is ")


class UnknownTextError(E2HInputError):
    """Text that matches no keyword of the model's vocabulary."""


def tokenize(text: str) -> list[str]:
    """Lower-case words of ``text`` (letters only)."""
    return re.findall(r"[a-z]+", text.lower())


def phrases_for(keyword: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(gerund, imperative) phrases of a keyword; a keyword without a table entry uses itself."""
    if keyword in KEYWORD_PHRASES:
        return KEYWORD_PHRASES[keyword]
    plain = keyword.replace("_", " ")
    return (plain,), (plain,)


def descriptions(keyword: str) -> list[str]:
    """Every templated description of a keyword (prefix × gerund phrase, and imperatives)."""
    gerunds, imperatives = phrases_for(keyword)
    return [p + g for p in PREFIXES for g in gerunds] + list(imperatives)


@dataclass(frozen=True)
class MotionVocabulary:
    """The shared vocabulary: specials, text words, then ``n_codes`` motion tokens."""

    keywords: tuple[str, ...]
    words: tuple[str, ...]
    n_codes: int

    @classmethod
    def build(cls, keywords: Sequence[str], n_codes: int) -> MotionVocabulary:
        words = sorted({w for k in keywords for d in descriptions(k) for w in tokenize(d)})
        return cls(tuple(keywords), tuple(words), int(n_codes))

    @property
    def size(self) -> int:
        return len(SPECIALS) + len(self.words) + self.n_codes

    @property
    def motion_offset(self) -> int:
        return len(SPECIALS) + len(self.words)

    def keyword_words(self) -> dict[str, set[str]]:
        """The verb (first word) of every phrase, per keyword: what makes text match one."""
        out = {}
        for k in self.keywords:
            gerunds, imperatives = phrases_for(k)
            out[k] = {tokenize(p)[0] for p in gerunds + imperatives if tokenize(p)}
        return out

    def match(self, text: str) -> str:
        """The keyword whose phrases' verbs occur earliest in ``text``.

        Raises:
            UnknownTextError: no word of the text is a keyword verb.
        """
        words = tokenize(text)
        verbs = self.keyword_words()
        for word in words:
            for keyword in self.keywords:
                if word in verbs[keyword]:
                    return keyword
        raise UnknownTextError("<text>", "text", f"{text!r} matches no motion keyword "
                               f"(vocabulary: {', '.join(self.keywords)})")

    def encode_text(self, text: str) -> list[int]:
        """``<bos> words… <som>`` token ids; words outside the vocabulary are dropped.

        Raises:
            UnknownTextError: the text matches no keyword (see :meth:`match`).
        """
        self.match(text)
        index = {w: len(SPECIALS) + i for i, w in enumerate(self.words)}
        return [BOS] + [index[w] for w in tokenize(text) if w in index] + [SOM]

    def state(self) -> dict:
        return {"keywords": list(self.keywords), "words": list(self.words),
                "n_codes": self.n_codes}

    @classmethod
    def from_state(cls, state: Mapping) -> MotionVocabulary:
        return cls(tuple(state["keywords"]), tuple(state["words"]), int(state["n_codes"]))


@dataclass(frozen=True)
class LMSizes:
    """Transformer sizes (tiny / default / paper presets)."""

    vocab_size: int
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 3
    ffn_dim: int = 512
    max_len: int = 96          # positions: prompt + codes + end token
    dropout: float = 0.1


@dataclass(frozen=True)
class LMTraining:
    steps: int = 1500
    batch_size: int = 32
    lr: float = 1e-3
    weight_decay: float = 0.01


class MotionLM(nn.Module):
    """Decoder-only (causal) transformer: tokens (B, L) → next-token logits (B, L, V)."""

    def __init__(self, sizes: LMSizes):
        super().__init__()
        self.sizes = sizes
        self.token = nn.Embedding(sizes.vocab_size, sizes.d_model)
        self.position = nn.Embedding(sizes.max_len, sizes.d_model)
        layer = nn.TransformerEncoderLayer(sizes.d_model, sizes.n_heads, sizes.ffn_dim,
                                           sizes.dropout, activation="gelu", batch_first=True,
                                           norm_first=True)
        self.blocks = nn.TransformerEncoder(layer, sizes.n_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(sizes.d_model)
        self.head = nn.Linear(sizes.d_model, sizes.vocab_size, bias=False)
        self.head.weight = self.token.weight     # tied input/output embeddings

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        length = tokens.shape[1]
        if length > self.sizes.max_len:
            raise ValueError(f"sequence of {length} tokens exceeds max_len {self.sizes.max_len}")
        positions = torch.arange(length, device=tokens.device)
        x = self.token(tokens) + self.position(positions)[None]
        mask = nn.Transformer.generate_square_subsequent_mask(length, device=tokens.device)
        x = self.blocks(x, mask=mask, is_causal=True)
        return self.head(self.norm(x))


def training_sequence(prompt: Sequence[int], codes: Sequence[int], vocab: MotionVocabulary
                      ) -> tuple[list[int], list[int]]:
    """(input tokens, targets) of one pair; targets are -100 except for the motion part."""
    seq = list(prompt) + [vocab.motion_offset + int(c) for c in codes] + [EOM]
    targets = [-100] * len(seq)
    for i in range(len(prompt) - 1, len(seq) - 1):
        targets[i] = seq[i + 1]
    return seq, targets


def train_lm(pairs: Sequence[tuple[str, Sequence[Sequence[int]]]], vocab: MotionVocabulary,
             sizes: LMSizes, training: LMTraining, seed: int,
             progress: Callable[[int, dict[str, float]], None] | None = None
             ) -> tuple[MotionLM, dict[str, list[float]]]:
    """Train on (keyword, [code sequences]) pairs; each step draws clips, one code sequence
    (tokenizer phase offset) and one templated description of the clip's keyword.

    Returns the model (eval mode) and the loss history (one entry per 10 steps).
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    texts = {k: descriptions(k) for k in {k for k, _ in pairs}}
    model = MotionLM(sizes)
    optimiser = torch.optim.AdamW(model.parameters(), lr=training.lr,
                                  weight_decay=training.weight_decay)
    warmup = max(1, training.steps // 20)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda s: min(1.0, (s + 1) / warmup)
        * 0.5 * (1 + math.cos(math.pi * s / training.steps)))
    history: dict[str, list[float]] = {"loss": [], "accuracy": []}
    run_loss = run_acc = 0.0
    model.train()
    start = time.perf_counter()
    for step in range(training.steps):
        batch = []
        for k in rng.integers(0, len(pairs), training.batch_size):
            keyword, variants = pairs[k]
            codes = variants[rng.integers(0, len(variants))]
            text = texts[keyword][rng.integers(0, len(texts[keyword]))]
            codes = codes[: sizes.max_len - len(vocab.encode_text(text)) - 1]
            batch.append(training_sequence(vocab.encode_text(text), codes, vocab))
        length = max(len(s) for s, _ in batch)
        tokens = torch.full((len(batch), length), PAD, dtype=torch.long)
        targets = torch.full((len(batch), length), -100, dtype=torch.long)
        for i, (s, t) in enumerate(batch):
            tokens[i, : len(s)] = torch.tensor(s)
            targets[i, : len(t)] = torch.tensor(t)
        logits = model(tokens)
        loss = F.cross_entropy(logits.reshape(-1, sizes.vocab_size), targets.reshape(-1),
                               ignore_index=-100)
        optimiser.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimiser.step()
        schedule.step()
        with torch.no_grad():
            valid = targets != -100
            run_acc += float((logits.argmax(-1)[valid] == targets[valid]).float().mean())
        run_loss += float(loss.detach())
        if (step + 1) % 10 == 0:
            history["loss"].append(run_loss / 10)
            history["accuracy"].append(run_acc / 10)
            run_loss = run_acc = 0.0
            if progress:
                progress(step + 1, {"loss": history["loss"][-1],
                                    "accuracy": history["accuracy"][-1],
                                    "elapsed_s": time.perf_counter() - start})
    model.eval()
    return model, history


@torch.no_grad()
def sample_codes(model: MotionLM, vocab: MotionVocabulary, text: str, n_samples: int = 1,
                 temperature: float = 1.0, top_k: int | None = 20, min_tokens: int = 2,
                 max_tokens: int = 50, generator: torch.Generator | None = None
                 ) -> list[list[int]]:
    """Sample ``n_samples`` code sequences for ``text``.

    Only motion tokens and ``<eom>`` can be drawn; ``<eom>`` not before ``min_tokens`` codes;
    a sequence stops at ``<eom>`` or after ``max_tokens`` codes (also capped by the model's
    ``max_len``). ``temperature`` 0 means greedy.

    Raises:
        UnknownTextError: the text matches no keyword of the vocabulary.
    """
    model.eval()
    prompt = vocab.encode_text(text)
    max_tokens = min(int(max_tokens), model.sizes.max_len - len(prompt))
    if max_tokens < 1:
        raise ValueError(f"prompt of {len(prompt)} tokens leaves no room (max_len "
                         f"{model.sizes.max_len})")
    tokens = torch.tensor([prompt] * n_samples, dtype=torch.long)
    allowed = torch.full((vocab.size,), float("-inf"))
    allowed[vocab.motion_offset:] = 0.0
    allowed[EOM] = 0.0
    done = torch.zeros(n_samples, dtype=torch.bool)
    out: list[list[int]] = [[] for _ in range(n_samples)]
    for step in range(max_tokens):
        logits = model(tokens)[:, -1] + allowed
        if step < min_tokens:
            logits[:, EOM] = float("-inf")
        if temperature <= 0:
            choice = logits.argmax(-1)
        else:
            logits = logits / temperature
            if top_k:
                kth = torch.topk(logits, min(top_k, logits.shape[-1]), dim=-1).values[:, -1:]
                logits = logits.masked_fill(logits < kth, float("-inf"))
            choice = torch.multinomial(F.softmax(logits, -1), 1, generator=generator)[:, 0]
        for i in range(n_samples):
            if done[i]:
                continue
            if int(choice[i]) == EOM:
                done[i] = True
            else:
                out[i].append(int(choice[i]) - vocab.motion_offset)
        if bool(done.all()):
            break
        tokens = torch.cat([tokens, choice[:, None]], dim=1)
    return out


def lm_state(model: MotionLM, vocab: MotionVocabulary, training: LMTraining) -> dict:
    return {"sizes": asdict(model.sizes), "vocab": vocab.state(), "training": asdict(training),
            "state_dict": model.state_dict()}


def load_lm_state(state: dict) -> tuple[MotionLM, MotionVocabulary]:
    model = MotionLM(LMSizes(**state["sizes"]))
    model.load_state_dict(state["state_dict"])
    model.eval()
    return model, MotionVocabulary.from_state(state["vocab"])
