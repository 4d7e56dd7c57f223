"""The shared text + motion vocabulary of the language model, and the keyword phrasings.

Descriptions come from the keyword and templated phrasings (:data:`KEYWORD_PHRASES`: "a person
is running", "jog forward", ...), so free text near a keyword works; text with no word of any
keyword's phrases is refused with :class:`UnknownTextError`, which names the vocabulary. Token
ids: the :data:`SPECIALS`, then the text words, then the tokenizer's ``n_codes`` motion codes.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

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
