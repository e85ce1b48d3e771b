#!/usr/bin/env python3
"""List the `pub` items of a crate's src/ whose name appears nowhere outside it.

usage: .ci/pub-unused.py ROOT CRATE_SRC [--all]   (e.g. `.ci/pub-unused.py . optimizer/src`)
Items outside #[cfg(test)] modules: pub fn/struct/enum/const/static/type/mod/trait/union, pub fields (`pub name:`)
and pub methods (pub fn inside impl). `pub use` re-exports are not items. "Outside":
every .rs and .md file of ROOT not under CRATE_SRC (target dirs skipped), plus the code
blocks of doc comments inside CRATE_SRC (doc examples are outside users). A name is
matched as a word, so a common one (`new`) always counts as used: the list is of the
items surely unused outside, for a reader to judge (a type may be unnamed outside and
still be part of the API, as a public field's or function's type). Not run by .ci/run."""
import importlib.util, os, re, sys

# The lexing and the test spans of long-code.py, beside this file.
_spec = importlib.util.spec_from_file_location(
    'long_code', os.path.join(os.path.dirname(os.path.abspath(__file__)), 'long-code.py'))
_lc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_lc)

root, src = sys.argv[1], os.path.normpath(sys.argv[2])
show_all = '--all' in sys.argv
ITEM = re.compile(r'^\s*pub\s+(?:unsafe\s+|async\s+|const\s+(?=fn))*(fn|struct|enum|const|static|type|mod|trait|union)\s+([A-Za-z_][A-Za-z0-9_]*)')
FIELD = re.compile(r'^\s*pub\s+([a-z_][A-Za-z0-9_]*)\s*:')
items = []   # (kind, name, path, line)
outside = []
doc_code = []
for dp, dn, fn in os.walk(root):
    dn[:] = [d for d in dn if d not in ('target', 'target-rel', '.git')]
    for f in fn:
        if not (f.endswith('.rs') or f.endswith('.md') or f.endswith('.toml')):
            continue
        path = os.path.normpath(os.path.join(dp, f))
        text = open(path, encoding='utf-8', errors='replace').read()
        rel = os.path.relpath(path, root)
        if os.path.normpath(rel).startswith(os.path.relpath(src, root) + os.sep) and f.endswith('.rs'):
            in_code = False
            blanked = _lc.blank(text)
            test_lines = set()
            for a, b in _lc.test_spans(blanked):
                test_lines.update(range(blanked.count('\n', 0, a) + 1, blanked.count('\n', 0, b) + 2))
            for i, line in enumerate(text.split('\n'), 1):
                if i in test_lines:
                    continue
                s = line.strip()
                if s.startswith('//!') or s.startswith('///'):
                    body = s[3:].strip()
                    if body.startswith('```'):
                        in_code = not in_code
                    elif in_code:
                        doc_code.append(body)
                    continue
                m = ITEM.match(line)
                if m:
                    items.append((m.group(1), m.group(2), rel, i))
                    continue
                m = FIELD.match(line)
                if m:
                    items.append(('field', m.group(1), rel, i))
        elif f.endswith('.rs') or f.endswith('.md'):
            outside.append(text)
corpus = '\n'.join(outside + doc_code)
words = set(re.findall(r'[A-Za-z_][A-Za-z0-9_]*', corpus))
unused = [it for it in items if it[1] not in words]
print(f'{len(items)} pub items, {len(unused)} named nowhere outside {src}')
try:
    for kind, name, rel, line in (items if show_all else unused):
        print(f'  {rel}:{line}  {kind} {name}')
except BrokenPipeError:
    pass
