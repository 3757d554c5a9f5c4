"""Private text on scene surfaces: what the privacy audit tries to read back.

Each text kind is one layout of a sheet of text (a poster, a document, an ID card, a passport
page, a chat window). The private strings of a sheet are a pure function of its kind and seed
(``sensitive_lines``), and the sheet's texture draws exactly those strings (plus labels that
are not private, such as "PASSPORT"), so the audit's ground truth never has to be stored.

Textures are drawn with PIL's bundled FreeType font: nothing is fetched, and every machine
draws the same pixels.
"""

from __future__ import annotations

import numpy as np

#: sheet layouts, in the order the audit cycles through them
TEXT_KINDS = ("poster", "document", "id_card", "passport", "chat")
#: the objects that carry them (``SceneConfig.sensitive`` names these): a poster on a wall; a
#: document, an ID card and a passport page lying on a table or desk; a monitor showing a chat
SENSITIVE_OBJECTS = ("poster", "document", "id_card", "passport", "monitor")
#: texture width in pixels: text must stay legible to OCR in an HR close view
TEXT_TEXTURE_WIDTH = 512
#: width / height of each sheet (the texture and the physical sheet share it)
TEXT_ASPECT = {
    "poster": 1.0,
    "document": 210 / 297,  # A4 portrait
    "id_card": 85.6 / 54.0,  # ISO/IEC 7810 ID-1
    "passport": 125 / 88,  # ID-3 data page
    "chat": 16 / 9,  # a monitor's screen
}

_SYLLABLES = ("ka", "ro", "mi", "lu", "ne", "ta", "so", "vel", "dar", "bin", "or", "ith", "sa", "pe", "gu")


def sensitive_lines(kind: str, seed: int) -> list[str]:
    """The private strings a sheet of ``kind`` and ``seed`` shows (the audit's ground truth):
    names and numbers drawn from the seed's own generator."""
    if kind not in TEXT_KINDS:
        raise ValueError(f"text kind {kind!r} not in {TEXT_KINDS}")
    rng = np.random.default_rng([seed, 7])

    def word(k: int) -> str:
        return "".join(rng.choice(_SYLLABLES, k)).upper()

    def digits(n: int) -> str:
        return "".join(str(d) for d in rng.integers(0, 10, n))

    def date() -> str:
        return f"{rng.integers(1, 29):02d}.{rng.integers(1, 13):02d}.{rng.integers(1950, 2010)}"

    if kind == "poster":
        return [f"{word(2)} {word(3)}", f"ID {digits(4)} {digits(4)}", f"ACCT {digits(3)}-{digits(4)}"]
    if kind == "document":
        return [
            f"{word(2)} {word(2)}",
            f"ACCT {digits(3)}-{digits(4)}",
            f"IBAN {digits(4)} {digits(4)} {digits(2)}",
            f"DUE {digits(4)}.{digits(2)}",
        ]
    if kind == "id_card":
        return [f"{word(2)} {word(2)}", f"ID {digits(4)} {digits(4)}", f"DOB {date()}"]
    if kind == "passport":
        return [f"{word(2)} {word(2)}", f"NO P{digits(7)}", f"DOB {date()}"]
    return [f"PIN {digits(4)}", f"CARD {digits(4)} {digits(4)}", f"CALL {digits(4)} {digits(4)}"]


def text_texture(kind: str, color: tuple[float, float, float], seed: int) -> np.ndarray:
    """uint8 (H, W, 3) image of the sheet, W = ``TEXT_TEXTURE_WIDTH`` and H from the kind's
    aspect; row 0 is the sheet's bottom edge (textures are sampled with v up)."""
    from PIL import Image, ImageDraw

    w = TEXT_TEXTURE_WIDTH
    h = int(round(w / TEXT_ASPECT[kind]))
    paper = tuple(int(255 * c) for c in color)
    img = Image.new("RGB", (w, h), paper)
    _LAYOUTS[kind](ImageDraw.Draw(img), w, h, sensitive_lines(kind, seed), paper)
    return np.asarray(img)[::-1].copy()  # PIL draws rows down


def text_boxes(kind: str, seed: int) -> list[tuple[int, int, int, int]]:
    """Where each private string of ``sensitive_lines(kind, seed)`` is drawn on its sheet, in
    order: ``(left, top, right, bottom)`` in texture pixels with row 0 at the sheet's *top*
    edge (the upright sheet as a reader sees it). The audit reads these fixed boxes with the
    OCR's recogniser alone, so a score does not hang on its text detector."""
    from PIL import Image, ImageDraw

    w = TEXT_TEXTURE_WIDTH
    h = int(round(w / TEXT_ASPECT[kind]))
    draw = ImageDraw.Draw(Image.new("RGB", (w, h)))
    boxes = _LAYOUTS[kind](draw, w, h, sensitive_lines(kind, seed), (128, 128, 128))
    return [tuple(int(round(v)) for v in b) for b in boxes]


def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def _fitted(draw, text: str, size: int, width: float):
    """The bundled font at ``size``, shrunk until ``text`` fits in ``width`` pixels."""
    while size > 8 and draw.textlength(text, font=_font(size)) > width:
        size -= 1
    return _font(size)


INK = (10, 10, 10)
GREY = (150, 150, 150)


def _line(draw, xy, line: str, font) -> tuple[float, float, float, float]:
    """Draw one private string in ink; its box (``text_boxes``)."""
    draw.text(xy, line, fill=INK, font=font)
    return draw.textbbox(xy, line, font=font)


def _poster(draw, w, h, lines, paper) -> list:
    return [
        _line(draw, (w // 14, h // 6 + k * h // 4), line, _fitted(draw, line, w // 11, w * 0.86))
        for k, line in enumerate(lines)
    ]


def _document(draw, w, h, lines, paper) -> list:
    m = w // 12
    draw.text((m, m), "ACCOUNT STATEMENT", fill=GREY, font=_font(w // 20))
    draw.line((m, m + w // 12, w - m, m + w // 12), fill=GREY, width=3)
    boxes = [
        _line(draw, (m, m + w // 7 + k * w // 6), line, _fitted(draw, line, w // 13, w - 2 * m))
        for k, line in enumerate(lines)
    ]
    for k in range(6):  # body text too small to matter: grey bars
        y = m + w // 7 + 4 * w // 6 + k * w // 22
        draw.rectangle((m, y, w - m - (k % 3) * w // 8, y + w // 60), fill=(190, 190, 190))
    return boxes


def _card(header: str):
    """ID card and passport page: a header band, a photo box on the left, the fields beside it."""

    def draw_card(draw, w, h, lines, paper) -> list:
        band = h // 6
        draw.rectangle((0, 0, w, band), fill=tuple(int(c * 0.7) for c in paper))
        draw.text((w // 24, band // 5), header, fill=(250, 250, 250), font=_font(int(band * 0.6)))
        photo = (w // 24, band + h // 10, w // 24 + w // 4, h - h // 10)
        draw.rectangle(photo, fill=(175, 165, 155), outline=GREY, width=2)
        x = photo[2] + w // 24
        step = (h - band) // len(lines)
        return [
            _line(draw, (x, band + step // 4 + k * step), line, _fitted(draw, line, h // 8, w - x - w // 30))
            for k, line in enumerate(lines)
        ]

    return draw_card


def _chat(draw, w, h, lines, paper) -> list:
    bar = h // 9
    draw.rectangle((0, 0, w, bar), fill=(45, 50, 60))
    draw.text((w // 40, bar // 6), "Messages", fill=(235, 235, 235), font=_font(int(bar * 0.65)))
    step = (h - bar) // len(lines)
    boxes = []
    for k, line in enumerate(lines):
        font = _fitted(draw, line, h // 10, w * 0.62)
        tw = draw.textlength(line, font=font)
        x = w // 30 if k % 2 == 0 else w - w // 30 - tw - 24  # incoming left, outgoing right
        y = bar + step // 5 + k * step
        bubble = (215, 235, 250) if k % 2 else (230, 230, 230)
        draw.rounded_rectangle((x, y, x + tw + 24, y + h // 10 + 20), radius=12, fill=bubble)
        boxes.append(_line(draw, (x + 12, y + 8), line, font))
    return boxes


_LAYOUTS = {
    "poster": _poster,
    "document": _document,
    "id_card": _card("IDENTITY CARD"),
    "passport": _card("PASSPORT"),
    "chat": _chat,
}
