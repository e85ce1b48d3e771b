#!/usr/bin/env python3
"""List every fn longer than N lines outside test code, and .rs files over M lines.

usage: .ci/long-code.py [ROOT [N [M]]]   (defaults: . 100 600). Not run by .ci/run.

Brace counting over a lexed view of the source (strings, chars, comments blanked).
Test code: files under a tests/ dir, files named tests.rs, and items after #[cfg(test)]
(the module or fn it annotates is skipped)."""
import os, re, sys


def blank(src):
    """Replace comments, strings and char literals by spaces (keep newlines)."""
    out = []; i = 0; n = len(src)
    while i < n:
        c = src[i]
        if src.startswith('//', i):
            j = src.find('\n', i); j = n if j < 0 else j
            out.append(' ' * (j - i)); i = j
        elif src.startswith('/*', i):
            depth = 1; j = i + 2
            while j < n and depth:
                if src.startswith('/*', j): depth += 1; j += 2
                elif src.startswith('*/', j): depth -= 1; j += 2
                else: j += 1
            out.append(re.sub(r'[^\n]', ' ', src[i:j])); i = j
        elif c == 'r' and re.match(r'r#*"', src[i:i+10]) and (i == 0 or not (src[i-1].isalnum() or src[i-1] == '_')):
            m = re.match(r'r(#*)"', src[i:]); hashes = m.group(1)
            end = src.find('"' + hashes, i + len(m.group(0)))
            end = n if end < 0 else end + 1 + len(hashes)
            out.append(re.sub(r'[^\n]', ' ', src[i:end])); i = end
        elif c == '"':
            j = i + 1
            while j < n and src[j] != '"':
                j += 2 if src[j] == '\\' else 1
            out.append(re.sub(r'[^\n]', ' ', src[i:j+1])); i = j + 1
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", src[i:])
            if m:
                out.append(' ' * len(m.group(0))); i += len(m.group(0))
            else:
                out.append(c); i += 1  # lifetime
        else:
            out.append(c); i += 1
    return ''.join(out)

def match_brace(text, open_idx):
    depth = 0
    for k in range(open_idx, len(text)):
        if text[k] == '{': depth += 1
        elif text[k] == '}':
            depth -= 1
            if depth == 0: return k
    return len(text) - 1

def test_spans(text):
    spans = []
    for m in re.finditer(r'#\[cfg\(test\)\]', text):
        # the next item: up to its first '{' or ';'
        k = m.end()
        while k < len(text) and text[k] not in '{;': k += 1
        if k < len(text) and text[k] == '{':
            spans.append((m.start(), match_brace(text, k)))
        else:
            spans.append((m.start(), k))
    return spans

def is_test_path(path):
    parts = path.split(os.sep)
    return 'tests' in parts[:-1] or parts[-1] == 'tests.rs' or 'target' in parts or 'target-rel' in parts

def main():
    ROOT = sys.argv[1] if len(sys.argv) > 1 else '.'
    LIMIT = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    FILE_LIMIT = int(sys.argv[3]) if len(sys.argv) > 3 else 600
    fns = []; big_files = []
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames if d not in ('target', 'target-rel', '.git')]
        for f in filenames:
            if not f.endswith('.rs'): continue
            path = os.path.relpath(os.path.join(dirpath, f), ROOT)
            if is_test_path(path): continue
            src = open(os.path.join(dirpath, f), encoding='utf-8').read()
            text = blank(src)
            spans = test_spans(text)
            in_test = lambda pos: any(a <= pos <= b for a, b in spans)
            # non-test line count of the file
            lines = src.count('\n')
            test_lines = sum(text.count('\n', a, b + 1) for a, b in spans)
            if lines - test_lines > FILE_LIMIT:
                big_files.append((lines - test_lines, lines, path))
            for m in re.finditer(r'\bfn\s+([A-Za-z_][A-Za-z0-9_]*)', text):
                if in_test(m.start()): continue
                k = m.end(); depth = 0
                # find the body's '{' (skip generics/params; stop at ';' = declaration)
                while k < len(text):
                    ch = text[k]
                    if ch in '(<[': depth += 1
                    elif ch in ')>]': depth -= 1
                    elif ch == ';' and depth <= 0: k = -1; break
                    elif ch == '{' and depth <= 0: break
                    k += 1
                if k < 0 or k >= len(text): continue
                end = match_brace(text, k)
                start_line = text.count('\n', 0, m.start()) + 1
                end_line = text.count('\n', 0, end) + 1
                length = end_line - start_line + 1
                if length > LIMIT:
                    fns.append((length, path, start_line, m.group(1)))

    print(f'fns over {LIMIT} lines outside tests:')
    for length, path, line, name in sorted(fns, reverse=True):
        print(f'  {length:4d}  {path}:{line}  {name}')
    print(f'files over {FILE_LIMIT} non-test lines (non-test / total):')
    for nt, total, path in sorted(big_files, reverse=True):
        print(f'  {nt:4d} / {total:4d}  {path}')


if __name__ == '__main__':
    main()
