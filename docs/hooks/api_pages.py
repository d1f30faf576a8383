"""MkDocs hook: one API page per public module of pmp_schema, and no public name without a docstring.

A module is public when no part of its dotted name starts with an underscore. Its page is generated at
build time (``api/<module>.md`` holding mkdocstrings' ``::: <module>``), so that a new module has a page
without anyone writing one; the navigation lists the pages by package. A public function, class or
method without a docstring is a warning, which ``mkdocs build --strict`` turns into a failure.
"""

from __future__ import annotations

import ast
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.plugins import get_plugin_logger
from mkdocs.structure.files import File, Files

PACKAGE = "pmp_schema"
API_TITLE = "API reference"
log = get_plugin_logger("api_pages")


def public_modules(root: Path) -> list[str]:
    """Dotted names of the public modules of the package at ``root`` (its directory), sorted."""
    names = []
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if not any(p.startswith("_") for p in parts):
            names.append(".".join(parts))
    return sorted(names)


def _source(root: Path, module: str) -> Path:
    base = root.parent.joinpath(*module.split("."))
    return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")


def undocumented(tree: ast.Module) -> list[str]:
    """Public functions, classes and methods of a module's syntax tree that have no docstring."""
    missing = [] if ast.get_docstring(tree) else ["(module)"]
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef) and not node.name.startswith("_"):
            if not ast.get_docstring(node):
                missing.append(node.name)
            if isinstance(node, ast.ClassDef):
                missing += [f"{node.name}.{m.name}" for m in node.body
                            if isinstance(m, ast.FunctionDef | ast.AsyncFunctionDef)
                            and not m.name.startswith("_") and not ast.get_docstring(m)]
    return missing


def _summary(root: Path, module: str) -> str:
    doc = ast.get_docstring(ast.parse(_source(root, module).read_text(encoding="utf-8"))) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _root(config: MkDocsConfig) -> Path:
    return Path(config.config_file_path).parent / PACKAGE


def _nav(modules: list[str]) -> list:
    """Pages grouped by the package that holds them (a package's own page first)."""
    packages = [m for m in modules if m.count(".") == 1 and any(n.startswith(m + ".") for n in modules)]
    nav: list = ["api/index.md", {PACKAGE: f"api/{PACKAGE}.md"}]
    top = [m for m in modules if m.count(".") == 1 and m not in packages]
    nav += [{m: f"api/{m}.md"} for m in top]
    for p in packages:
        nav.append({p: [{m: f"api/{m}.md"} for m in modules if m == p or m.startswith(p + ".")]})
    return nav


def on_config(config: MkDocsConfig) -> MkDocsConfig:
    """Put the generated pages into the navigation in place of the API reference's index entry."""
    modules = public_modules(_root(config))
    for i, entry in enumerate(config.nav or []):
        if isinstance(entry, dict) and API_TITLE in entry:
            config.nav[i] = {API_TITLE: _nav(modules)}
    return config


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add one page per public module and an index of them; warn of every public name without a docstring."""
    root = _root(config)
    modules = public_modules(root)
    rows = []
    for module in modules:
        for name in undocumented(ast.parse(_source(root, module).read_text(encoding="utf-8"))):
            log.warning(f"{module}: {name} has no docstring")
        files.append(File.generated(config, f"api/{module}.md", content=f"::: {module}\n"))
        rows.append(f"| [`{module}`]({module}.md) | {_summary(root, module).replace('|', '&#124;')} |")
    index = ("# API reference\n\nEvery public module of the package, generated from its docstrings "
             "(Google style, SI units).\n\n| module | what it holds |\n|---|---|\n" + "\n".join(rows) + "\n")
    files.append(File.generated(config, "api/index.md", content=index))
    return files
