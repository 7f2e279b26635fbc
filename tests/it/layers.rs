//! The library's imports form layers without loops: no file imports
//! (through `crate::` or `super::` paths, re-exports followed to the file
//! that defines the name) from a file that imports it back, however far
//! round, and no folder imports from a layer above its own. The check
//! reads `src/` as text (comments left out), so it fails on the commit
//! that adds a loop or an upward import, naming it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module's layer: a module may import only from lower
/// layers (ARCHITECTURE.md draws the same floors).
const LAYERS: &[(&str, u32)] = &[
    ("machine", 1),
    ("fingerprint", 1),
    ("simd", 0),
    ("warning", 1),
    ("ledger", 1),
    ("contact", 1),
    ("error", 2),
    ("material", 3),
    ("network", 3),
    ("sheet", 4),
    ("integrators", 5),
    ("coupling", 6),
    ("scenario", 6),
    ("simulation", 7),
    ("output", 8),
    ("studies", 9), // an older tree's (MAILLE_LAYERS_SRC): the studies now live in cli/src/studies
    ("sweep", 9),
];

type Module = Vec<String>;

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "bin") {
                files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module a file defines: `src/a/b.rs` is `a::b`, `src/a/mod.rs` is `a`.
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Module = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts
}

/// The text without `//` comments (doc comments included; a `//` inside a
/// string is kept).
fn code(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let mut in_string = false;
        let b = line.as_bytes();
        let mut end = b.len();
        for i in 0..b.len() {
            match b[i] {
                b'"' if i == 0 || b[i - 1] != b'\\' => in_string = !in_string,
                b'/' if !in_string && b.get(i + 1) == Some(&b'/') => {
                    end = i;
                    break;
                }
                _ => {}
            }
        }
        out.push_str(&line[..end]);
        out.push('\n');
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths of a `use`-like tree at the start of `s`: `a::b::{c, d::e}`
/// gives `a::b::c` and `a::b::d::e`.
fn tree(s: &str) -> Vec<Vec<String>> {
    let mut prefix = Vec::new();
    let mut rest = s;
    loop {
        let ident: String = rest.chars().take_while(|&c| is_ident(c)).collect();
        if ident.is_empty() {
            break;
        }
        rest = &rest[ident.len()..];
        prefix.push(ident);
        let trimmed = rest.trim_start();
        if let Some(r) = trimmed.strip_prefix("::") {
            rest = r.trim_start();
            if let Some(group) = rest.strip_prefix('{') {
                // the group, to its matching brace, split at top-level commas
                let (mut depth, mut start, mut items) = (0, 0, Vec::new());
                for (i, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => {
                            items.push(&group[start..i]);
                            break;
                        }
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            items.push(&group[start..i]);
                            start = i + 1;
                        }
                        _ => {}
                    }
                }
                let mut out = Vec::new();
                for item in items {
                    let item = item.trim();
                    for t in tree(item) {
                        let mut p = prefix.clone();
                        p.extend(t);
                        out.push(p);
                    }
                }
                return out;
            }
        } else {
            break;
        }
    }
    vec![prefix]
}

/// `path` as written in `module`, made absolute (`crate::`, `super::`,
/// `self::`, or a child module's name).
fn absolute(module: &Module, path: &[String]) -> Module {
    match path.first().map(String::as_str) {
        Some("crate") => path[1..].to_vec(),
        Some("super") => {
            let mut base = module.clone();
            base.pop();
            let mut rest = &path[1..];
            while rest.first().is_some_and(|p| p == "super") {
                base.pop();
                rest = &rest[1..];
            }
            base.extend(rest.iter().cloned());
            base
        }
        Some("self") => {
            let mut base = module.clone();
            base.extend(path[1..].iter().cloned());
            base
        }
        _ => {
            let mut base = module.clone();
            base.extend(path.iter().cloned());
            base
        }
    }
}

struct Crate {
    modules: BTreeSet<Module>,
    /// (module, name) → the path it re-exports, absolute.
    reexports: BTreeMap<(Module, String), Module>,
}

impl Crate {
    /// The file a path reaches: its longest prefix that is a module, and
    /// through that module's re-export of the next name, where it has one.
    fn target(&self, path: &Module, depth: u32) -> Option<Module> {
        for k in (0..=path.len()).rev() {
            let prefix = path[..k].to_vec();
            if self.modules.contains(&prefix) {
                if let Some(name) = path.get(k)
                    && depth < 8
                    && let Some(to) = self.reexports.get(&(prefix.clone(), name.clone()))
                {
                    return self.target(to, depth + 1);
                }
                return Some(prefix);
            }
        }
        None
    }
}

/// Every `crate::`/`super::` path of a file's code (and each `use` tree's
/// leaves).
fn references(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for key in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(at) = code[from..].find(key) {
            let i = from + at;
            from = i + key.len();
            if code[..i].chars().next_back().is_some_and(is_ident) {
                continue;
            }
            out.extend(tree(&code[i..]));
        }
    }
    out
}

#[test]
fn the_library_s_imports_form_layers_without_loops() {
    // (`MAILLE_LAYERS_SRC` checks another tree: an older commit's `src`.)
    let src = std::env::var_os("MAILLE_LAYERS_SRC")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("src"));
    let mut all = Vec::new();
    files(&src, &mut all);
    let texts: Vec<(Module, String)> = all
        .iter()
        .map(|f| {
            (
                module_of(&src, f),
                code(&std::fs::read_to_string(f).unwrap()),
            )
        })
        .collect();
    let mut krate = Crate {
        modules: texts.iter().map(|(m, _)| m.clone()).collect(),
        reexports: BTreeMap::new(),
    };
    for (m, text) in &texts {
        let mut from = 0;
        while let Some(at) = text[from..].find("pub use ") {
            let i = from + at + "pub use ".len();
            from = i;
            for path in tree(&text[i..]) {
                let name = path.last().cloned().unwrap_or_default();
                krate
                    .reexports
                    .insert((m.clone(), name), absolute(m, &path));
            }
        }
    }
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, text) in &texts {
        for path in references(text) {
            let abs = absolute(m, &path);
            if let Some(t) = krate.target(&abs, 0)
                && t != *m
                && !t.is_empty()
            {
                edges.entry(m.clone()).or_default().insert(t);
            }
        }
    }
    assert!(
        edges.len() > 30,
        "the scan found too few imports: {edges:?}"
    );

    // No loop between files: a depth-first search for a back edge.
    fn visit(
        v: &Module,
        edges: &BTreeMap<Module, BTreeSet<Module>>,
        state: &mut BTreeMap<Module, u8>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        state.insert(v.clone(), 1);
        stack.push(v.clone());
        for w in edges.get(v).into_iter().flatten() {
            match state.get(w).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|x| x == w).unwrap();
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(w.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(w, edges, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in krate.modules.iter() {
        if state.get(v).copied().unwrap_or(0) == 0
            && let Some(cycle) = visit(v, &edges, &mut state, &mut Vec::new())
        {
            let names: Vec<String> = cycle.iter().map(|m| m.join("/")).collect();
            panic!("an import loop: {}", names.join(" → "));
        }
    }

    // No folder imports from a layer above its own.
    let layer = |m: &Module| -> u32 {
        let top = m[0].as_str();
        LAYERS
            .iter()
            .find(|(n, _)| *n == top)
            .map(|l| l.1)
            .unwrap_or_else(|| panic!("`{top}` has no layer: add it to LAYERS"))
    };
    let mut upward = Vec::new();
    for (from, tos) in &edges {
        if from.is_empty() {
            continue;
        }
        for to in tos {
            if from[0] != to[0] && layer(to) >= layer(from) {
                upward.push(format!("{} → {}", from.join("/"), to.join("/")));
            }
        }
    }
    assert!(
        upward.is_empty(),
        "imports across or up the layers: {upward:#?}"
    );
}

/// ARCHITECTURE.md's pictures of a step name the phases as the code does:
/// every name in its `text` blocks that reads as code (`snake_case`, or
/// `Type::name`) is a function, type, module or field in `src/` or `cli/src/`.
#[test]
fn architecture_s_step_pictures_name_what_the_code_has() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let mut all = Vec::new();
    files(&root.join("src"), &mut all);
    files(&root.join("cli/src"), &mut all);
    let mut defined = std::collections::BTreeSet::new();
    for f in &all {
        let text = std::fs::read_to_string(f).unwrap();
        if let Some(stem) = f.file_stem().and_then(|s| s.to_str()) {
            defined.insert(stem.to_string());
        }
        for key in [
            "fn ", "struct ", "enum ", "trait ", "mod ", "type ", "const ",
        ] {
            for (i, _) in text.match_indices(key) {
                let name: String = text[i + key.len()..]
                    .chars()
                    .take_while(|c| is_ident(*c))
                    .collect();
                defined.insert(name);
            }
        }
        // fields: `name:` at the start of a line
        for line in text.lines() {
            let t = line
                .trim_start()
                .trim_start_matches("pub(super) ")
                .trim_start_matches("pub(crate) ")
                .trim_start_matches("pub ");
            let name: String = t.chars().take_while(|c| is_ident(*c)).collect();
            if !name.is_empty() && t[name.len()..].starts_with(':') {
                defined.insert(name);
            }
        }
    }
    let mut blocks = doc.split("```text\n").skip(1);
    let mut missing = Vec::new();
    let mut checked = 0;
    for block in blocks.by_ref() {
        let block = block.split("```").next().unwrap();
        let chars: Vec<char> = block.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let prev = if i > 0 { chars[i - 1] } else { ' ' };
            if is_ident(chars[i]) && !is_ident(prev) && prev.is_ascii() && prev != '.' {
                let mut j = i;
                while j < chars.len()
                    && (is_ident(chars[j]) || (chars[j] == ':' && chars.get(j + 1) == Some(&':')))
                {
                    j += if chars[j] == ':' { 2 } else { 1 };
                }
                let word: String = chars[i..j].iter().collect();
                let next = chars.get(j).copied().unwrap_or(' ');
                if (word.contains('_') || word.contains("::")) && next.is_ascii() && next != '.' {
                    let last = word.rsplit("::").next().unwrap();
                    checked += 1;
                    if !defined.contains(last) {
                        missing.push(word);
                    }
                }
                i = j;
            } else {
                i += 1;
            }
        }
    }
    assert!(
        checked > 40,
        "only {checked} names found in ARCHITECTURE.md's pictures"
    );
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's pictures name what the code lacks: {missing:?}"
    );
}

/// Steps read as their phases: at most three functions in `src/` run past
/// 120 lines, none past 200 (issue 23's bar; a SIMD kernel that must stay
/// long says why in its doc comment). Lengths are brace spans of `fn`
/// items, comments and strings skipped.
#[test]
fn functions_stay_short() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut long = Vec::new();
    for f in &all {
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            let t = t
                .trim_start_matches("pub(crate) ")
                .trim_start_matches("pub(super) ")
                .trim_start_matches("pub ")
                .trim_start_matches("const ")
                .trim_start_matches("unsafe ");
            if !t.starts_with("fn ") || t.trim_end().ends_with(';') {
                continue;
            }
            let (mut depth, mut started, mut end) = (0i32, false, i);
            'scan: for (j, l) in lines.iter().enumerate().skip(i) {
                let l = code(l).replace("'{'", "").replace("'}'", "");
                let mut in_string = false;
                let mut prev = ' ';
                for c in l.chars() {
                    match c {
                        '"' if prev != '\\' => in_string = !in_string,
                        '{' if !in_string => {
                            depth += 1;
                            started = true;
                        }
                        '}' if !in_string => depth -= 1,
                        _ => {}
                    }
                    prev = c;
                    if started && depth == 0 {
                        end = j;
                        break 'scan;
                    }
                }
            }
            let n = end - i + 1;
            if n > 120 {
                let name: String = t[3..].chars().take_while(|c| is_ident(*c)).collect();
                long.push((
                    n,
                    format!("{}: {name}", f.strip_prefix(&src).unwrap().display()),
                ));
            }
        }
    }
    long.sort();
    assert!(
        long.len() <= 3 && long.iter().all(|(n, _)| *n <= 200),
        "functions over 120 lines: {long:?}"
    );
}
