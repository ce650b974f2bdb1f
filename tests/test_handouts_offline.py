"""The printable handouts typeset their formulas with no network: MathML written at build time, no CDN script.

A lesson page (nbconvert, tools.classroom.to_html) and a lab sheet page (tools.classroom.markdown_to_html) are
built from the course's own files without executing a notebook; every formula of the course's markdown (all
notebooks' markdown cells and labs/*.md) must convert, none falling back to TeX. Then the pages are opened in
headless Chromium with every non-file request aborted and the context offline: the formulas must be laid out
as MathML. Without Chromium the browser test is skipped with an install hint, except in CI (CI=true), where
that is a failure (as in tests/test_browser.py).
"""

import os
import re
from pathlib import Path

import nbformat
import pytest

from tools import browser, classroom

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
SHEETS = sorted((ROOT / "labs").glob("[0-9][0-9]_*.md"))
LESSON = ROOT / "notebooks" / "01_tilt_from_gravity.ipynb"
SHEET = ROOT / "labs" / "07_complementary_filter.md"
# a formula as MathJax finds it in Markdown: $$...$$, or $...$ within a paragraph
FORMULA = re.compile(r"\$\$.+?\$\$|\$(?:[^$\n]|\n(?![ \t]*\n))+?\$", re.S)
# a script, style sheet, font or image the page would fetch from the web
REMOTE = re.compile(
    r"""<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//"""
    r"""|@import\s+(?:url\()?\s*["']?\s*(?:https?:)?//|url\(\s*["']?\s*(?:https?:)?//""",
    re.I,
)


def _markdown_cells(path: Path) -> list[str]:
    return [c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "markdown"]


def _counts(page: str) -> tuple[int, int]:
    return page.count("<math "), page.count(f'class="{classroom.FALLBACK_CLASS}"')


def _lesson_page(log) -> str:
    """Lesson 01 as students get it, not executed, with a code cell and outputs holding dollar signs."""
    nb = nbformat.read(LESSON, as_version=4)
    code = nbformat.v4.new_code_cell('print(r"$\\frac{a}{b}$ costs $5")')
    code.outputs = [
        nbformat.v4.new_output("stream", name="stdout", text="$\\frac{a}{b}$ costs $5\n"),
        nbformat.v4.new_output("display_data", data={"text/latex": "$$\\sqrt{a_y^2 + a_z^2}$$",
                                                      "text/plain": "<IPython.core.display.Math object>"}),
    ]
    nb.cells.append(code)
    return classroom.to_html(nb, "01 tilt from gravity", log=log)


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    logs = []
    lesson = _lesson_page(logs.append)
    sheet = classroom.markdown_to_html(SHEET.read_text(encoding="utf-8"), SHEET.stem, log=logs.append)
    folder = tmp_path_factory.mktemp("handouts")
    (folder / "lesson.html").write_text(lesson, encoding="utf-8")
    (folder / "sheet.html").write_text(sheet, encoding="utf-8")
    return {"lesson": lesson, "sheet": sheet, "folder": folder, "logs": logs}


def test_pages_load_nothing_from_the_web(pages):
    for name in ("lesson", "sheet"):
        page = pages[name]
        assert not REMOTE.findall(page), f"{name} page fetches from the web: {REMOTE.findall(page)[:3]}"
        assert "mathjax" not in page.lower() and "require.min.js" not in page and "mermaid" not in page.lower()
        assert "<math " in page
    assert pages["logs"] == []


def test_dollars_in_code_and_outputs_are_left_alone(pages):
    lesson = pages["lesson"]
    # the code cell (highlighted by Pygments) and its stream output keep their text; the text/latex output is typeset
    assert "costs $5" in classroom.text_of_html(lesson).replace("\n", " ")
    assert classroom.text_of_html(lesson).count("$\\frac{a}{b}$") == 2
    latex = re.search(r'data-mime-type="text/latex"[^>]*>(.*?)</div>', lesson, re.S).group(1)
    assert "<math " in latex and "<msqrt>" in latex


def test_every_formula_of_the_course_converts():
    """All notebooks' markdown cells (one page) and every lab sheet: each formula becomes MathML, none falls back."""
    logs = []
    cells = [src for path in NOTEBOOKS for src in _markdown_cells(path)]
    expected = sum(len(FORMULA.findall(src)) for src in cells)
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(src) for src in cells])
    page = classroom.to_html(nb, "all lessons' markdown", log=logs.append)
    converted, fallback = _counts(page)
    assert fallback == 0 and logs == [], f"formulas kept as TeX in the lessons: {logs[:5]}"
    assert converted == expected > 500, f"{converted} of the lessons' {expected} formulas became MathML"
    assert "$" not in classroom.text_of_html(page), "a formula was left with its $ signs"
    total = converted
    for sheet in SHEETS:
        text = sheet.read_text(encoding="utf-8")
        page = classroom.markdown_to_html(text, sheet.stem, log=logs.append)
        converted, fallback = _counts(page)
        assert fallback == 0 and logs == [], f"{sheet.name}: formulas kept as TeX: {logs[:5]}"
        assert converted == len(FORMULA.findall(text)), sheet.name
        assert "$" not in classroom.text_of_html(page), f"{sheet.name}: a formula was left with its $ signs"
        total += converted
    assert total > 600


def test_a_formula_the_converter_cannot_handle_stays_visible_and_is_logged():
    logs = []
    page = classroom.markdown_to_html(
        "Fine: $\\frac{1}{2}$. Broken: $\\frac{a}{$. Unknown: $\\notacommand x$. "
        "Aligned: $$\\begin{aligned} a &= b \\\\ c &= d \\end{aligned}$$",
        "demo",
        log=logs.append,
    )
    converted, fallback = _counts(page)
    assert (converted, fallback) == (2, 2)
    text = classroom.text_of_html(page)
    assert "$\\frac{a}{$" in text and "$\\notacommand x$" in text
    assert len(logs) == 2 and "demo" in logs[0] and "\\frac{a}{" in logs[0] and "\\notacommand" in logs[1]
    # course-style TeX that latex2mathml spells otherwise: \arg, \operatorname with a digit, \mathsf in a superscript
    for tex in ("\\arg H(j\\omega)", "\\operatorname{atan2}(a_y, a_z)", "R_B^{\\mathsf T}"):
        mathml, why = classroom.tex_to_mathml(tex)
        assert mathml is not None and "\\" not in mathml, (tex, why)
    assert "<mi>atan2</mi>" in classroom.tex_to_mathml("\\operatorname{atan2}(a_y, a_z)")[0]  # upright
    assert "\U0001d5b3" in classroom.tex_to_mathml("R_B^{\\mathsf T}")[0]  # sans-serif T, drawn by any browser


# --------------------------------------------------------------------------------------
# In Chromium, offline
# --------------------------------------------------------------------------------------
LAYOUT_JS = """() => {
  const maths = Array.from(document.querySelectorAll('math'));
  const box = e => {
    const r = e.getBoundingClientRect();
    return {w: r.width, h: r.height, top: r.top, bottom: r.bottom};
  };
  const frac = document.querySelector('mfrac');
  const sub = document.querySelector('msub');
  const block = document.querySelector('math[display="block"]');
  return {
    count: maths.length,
    laidOut: maths.filter(m => { const b = box(m); return b.w > 0 && b.h > 0; }).length,
    display: maths.length ? getComputedStyle(maths[0]).display : null,
    blockDisplay: block ? getComputedStyle(block).display : null,
    block: block ? box(block) : null,
    base: sub ? box(sub.children[0]) : null,
    script: sub ? box(sub.children[1]) : null,
    num: frac ? box(frac.children[0]) : null,
    den: frac ? box(frac.children[1]) : null,
    text: document.body.innerText,
  };
}"""


@pytest.fixture(scope="module")
def offline_browser():
    try:
        import playwright  # noqa: F401
    except ImportError:
        why = "Playwright is not installed (python course.py setup installs it); " + browser.INSTALL_HINT
    else:
        why = None if browser.find_chromium() else "Chromium was not found; " + browser.INSTALL_HINT
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"the offline handout test cannot run in CI: {why}")
        pytest.skip(why)
    with browser.chromium() as ctx:
        requests = []

        def only_files(route):
            if route.request.url.startswith("file:"):
                route.continue_()
            else:
                requests.append(route.request.url)
                route.abort()

        ctx.route("**/*", only_files)
        ctx.set_offline(True)
        yield ctx, requests


@pytest.mark.parametrize("name", ["lesson", "sheet"])
def test_formulas_render_as_mathml_in_offline_chromium(pages, offline_browser, name):
    ctx, requests = offline_browser
    page = ctx.new_page()
    try:
        page.goto((pages["folder"] / f"{name}.html").as_uri(), wait_until="load")
        page.wait_for_timeout(300)
        res = page.evaluate(LAYOUT_JS)
        page.screenshot(path=str(pages["folder"] / f"{name}.png"), full_page=False)
    finally:
        page.close()
    assert requests == [], f"the {name} page asked the network for {requests[:3]}"
    converted, _ = _counts(pages[name])
    assert res["count"] == converted > 0
    assert res["laidOut"] == res["count"], f"{res['count'] - res['laidOut']} formulas have an empty box"
    # Chromium knows the elements as MathML (an unknown element would be display: inline) ...
    assert res["display"] in ("inline math", "block math", "math"), f"<math> shown as {res['display']!r}"
    # ... and lays them out: a subscript sits lower than its base, a fraction is stacked, a display formula is a block
    assert res["script"]["bottom"] > res["base"]["bottom"] + 1, (res["base"], res["script"])
    if name == "lesson":
        assert res["blockDisplay"] == "block math" and res["block"]["w"] > 50 and res["block"]["h"] > 10
        assert res["num"]["bottom"] <= res["den"]["top"] + 1, (res["num"], res["den"])
    for tex in ("$\\frac", "\\frac{", "$$", "\\theta", "\\omega"):
        assert tex not in res["text"].replace("$\\frac{a}{b}$ costs", ""), f"{tex!r} visible as text on the {name} page"
