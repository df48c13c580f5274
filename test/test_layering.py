"""
The package layering: no module imports a layer above its own, and no imports go round.

The layers are read from the README's "Layout" section (the ``text`` block whose
first word on each line is a layer, top first, followed by the modules and
subpackages in it), so the rule is written once.  Every import counts: at module
level, inside a function, and type-only ones (``if TYPE_CHECKING:``) for the
direction; type-only imports never run, so they are left out of the cycle check.
"""

import ast
from pathlib import Path
import re
from typing import Dict, Iterable, List, Set, Tuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('seating_planner', 'msg_adapters')


def read_layers(readme: str) -> List[Tuple[str, List[str]]]:
    """Return the README's layers, top first: ``[(layer, [module or subpackage, ...])]``."""
    section = readme.split('## Layout', 1)[1].split('\n## ', 1)[0]
    block = re.search(r'```text\n(.*?)```', section, re.S)
    assert block, 'the README Layout section has no ```text block of layers'
    layers = []
    for line in block.group(1).splitlines():
        words = line.split()
        if words:
            layers.append((words[0], [w.rstrip('/,') for w in words[1:]]))
    return layers


def module_files(root: Path = ROOT) -> Dict[str, Path]:
    """Return every module of :data:`PACKAGES`, dotted name -> file."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob('*.py')):
            parts = list(path.relative_to(root).with_suffix('').parts)
            if parts[-1] == '__init__':
                parts.pop()
            modules['.'.join(parts)] = path
    return modules


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == 'TYPE_CHECKING') or \
        (isinstance(test, ast.Attribute) and test.attr == 'TYPE_CHECKING')


def imports(name: str, source: str, is_package: bool,
            known: Iterable[str]) -> List[Tuple[str, bool, int]]:
    """
    Return the internal imports of module ``name``: ``(target, runs, line)``.

    ``runs`` is False for a type-only import.  ``from a import b`` names ``a.b``
    when that is a module, else ``a``.
    """
    known = set(known)
    package = name if is_package else name.rpartition('.')[0]
    found = []

    def visit(node, runs):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for item in child.body:
                    visit_one(item, False)
                for item in child.orelse:
                    visit_one(item, runs)
            else:
                visit_one(child, runs)

    def visit_one(node, runs):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append((alias.name, runs, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parts = package.split('.')
                parts = parts[:len(parts) - node.level + 1]
                base = '.'.join(parts + ([node.module] if node.module else []))
            for alias in node.names:
                full = f'{base}.{alias.name}'
                found.append((full if full in known else base, runs, node.lineno))
        else:
            visit(node, runs)

    visit(ast.parse(source), True)
    return [(t, r, n) for t, r, n in found if t.split('.')[0] in PACKAGES]


def layer_of(module: str, layers: List[Tuple[str, List[str]]]) -> int:
    """Return the index of ``module``'s layer (0 is the top), -1 when it is in none."""
    for index, (_, members) in enumerate(layers):
        for member in members:
            full = member if member in PACKAGES else f'seating_planner.{member}'
            if module == full or module.startswith(full + '.'):
                return index
    return 0 if module == 'seating_planner' else -1


def violations(graph: Dict[str, List[Tuple[str, bool, int]]],
               layers: List[Tuple[str, List[str]]]) -> List[str]:
    """Return every upward import of ``graph`` as a readable line."""
    bad = []
    for module, targets in sorted(graph.items()):
        own = layer_of(module, layers)
        for target, _, line in targets:
            other = layer_of(target, layers)
            if other < own:
                bad.append(f'{module}:{line} imports {target} ({layers[own][0]} -> '
                           f'{layers[other][0]}, a layer above)')
    return bad


def cycles(graph: Dict[str, List[Tuple[str, bool, int]]]) -> List[List[str]]:
    """Return the import cycles of ``graph`` (runtime imports only), each as a module path."""
    edges: Dict[str, Set[str]] = {m: set() for m in graph}
    for module, targets in graph.items():
        for target, runs, _ in targets:
            if not runs or target == module:
                continue
            edges[module].add(target)
            # Importing a.b.c first runs the packages a.b and a (unless already inside them).
            parent = target.rpartition('.')[0]
            while parent and parent not in PACKAGES:
                if not module.startswith(parent + '.') and parent != module:
                    edges[module].add(parent)
                parent = parent.rpartition('.')[0]
    found, state, stack = [], {}, []

    def walk(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                found.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                walk(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            walk(node)
    return found


def package_graph(root: Path = ROOT) -> Dict[str, List[Tuple[str, bool, int]]]:
    """Return the internal imports of every module of :data:`PACKAGES`."""
    files = module_files(root)
    return {name: imports(name, path.read_text(), path.name == '__init__.py', files)
            for name, path in files.items()}


@pytest.fixture(scope='module')
def layers():
    return read_layers((ROOT / 'README.md').read_text())


@pytest.fixture(scope='module')
def graph():
    return package_graph()


def test_every_module_is_in_one_layer(layers, graph):
    members = [m for _, ms in layers for m in ms]
    assert len(members) == len(set(members)), 'a module is named in two layers'
    assert [m for m in graph if layer_of(m, layers) < 0] == []


def test_no_module_imports_a_layer_above_its_own(layers, graph):
    assert violations(graph, layers) == []


def test_no_import_cycle(graph):
    assert cycles(graph) == []


def test_the_check_sees_an_upward_import_and_a_cycle(layers):
    """Check the check: a base module importing the planner is refused, and so is a cycle."""
    known = set(module_files())
    bad = {'seating_planner.errors': imports(
        'seating_planner.errors', 'def f():\n    from seating_planner.planner import plan\n',
        False, known)}
    assert len(violations(bad, layers)) == 1
    loop = {
        'seating_planner.a': imports('seating_planner.a', 'import seating_planner.b', False,
                                     known),
        'seating_planner.b': imports('seating_planner.b', 'def f():\n    import seating_planner.a',
                                     False, known),
    }
    assert cycles(loop) == [['seating_planner.a', 'seating_planner.b', 'seating_planner.a']]
    typed = {'seating_planner.b': imports(
        'seating_planner.b', 'if TYPE_CHECKING:\n    import seating_planner.a', False, known)}
    assert typed['seating_planner.b'][0][1] is False
