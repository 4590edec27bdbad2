//! Import-cycle check for the workspace (run by `.ci/run`; see docs/architecture.md, "No import cycles").
//!
//! Reads every crate's module tree (`src/lib.rs`, `src/main.rs`, `src/bin/*.rs` of the root
//! package and of `crates/*`), following `mod x;` lines to `x.rs`, `x/mod.rs` or a
//! `#[path]`. Test code is left out: any item under `#[cfg(test)]` (a `mod tests { .. }`
//! block, a `mod helpers;` declaration, a helper fn or use) is dropped before reading.
//!
//! File A uses file B when a `use` path or a qualified path in A's code (`crate::x::Y`,
//! `super::Y`, `sedof_core::x::Y`, `alias::Y` after `use ..::alias`) names an item that B
//! defines, or names B's module itself. Re-exports are followed to the file that defines
//! the name, so `use crate::Thing` where lib.rs has `pub use inner::Thing` is an edge to
//! inner.rs (and lib.rs's own `pub use` is its edge to inner.rs). `mod x;` is not a use.
//!
//! Cycles are the strongly connected components of that graph with more than one file;
//! for each, the shortest cycle is printed with the names used on every edge. Exit 1 if
//! any, else `import cycles: none (N files, M edges)` and exit 0. `--edges` lists them all.
//!
//! Dependency-free on purpose: CI compiles it with plain `rustc`.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::Path;
use std::process::ExitCode;

/// A token of Rust source; comments, whitespace, char literals and lifetimes are dropped.
#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    /// `::`
    Sep,
    Punct(char),
    Str(String),
    Num,
}

fn lex(src: &str) -> Vec<Tok> {
    let c: Vec<char> = src.chars().collect();
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    let ident_char = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if ch == '"' {
            let (s, j) = quoted(&c, i + 1);
            out.push(Tok::Str(s));
            i = j;
        } else if ch == '\'' {
            // 'x', '\n', '\u{..}' are char literals; 'a (no closing quote) is a lifetime.
            if at(i + 1) == '\\' {
                i += 3;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if at(i + 2) == '\'' {
                i += 3;
            } else {
                i += 1;
                while ident_char(at(i)) {
                    i += 1;
                }
            }
        } else if ident_char(ch) && !ch.is_ascii_digit() {
            let start = i;
            while ident_char(at(i)) {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let (next, after) = (at(i), at(i + 1));
            if (word == "r" || word == "br") && (next == '"' || (next == '#' && (after == '"' || after == '#'))) {
                let mut hashes = 0;
                while at(i) == '#' {
                    hashes += 1;
                    i += 1;
                }
                let start = i + 1;
                i = start;
                while i < c.len() && !(c[i] == '"' && (1..=hashes).all(|h| at(i + h) == '#')) {
                    i += 1;
                }
                out.push(Tok::Str(c[start..i.min(c.len())].iter().collect()));
                i += 1 + hashes;
            } else if word == "b" && next == '"' {
                let (s, j) = quoted(&c, i + 1);
                out.push(Tok::Str(s));
                i = j;
            } else if word == "b" && next == '\'' {
                i += if after == '\\' { 4 } else { 3 };
                while i < c.len() && c[i - 1] != '\'' {
                    i += 1;
                }
            } else if word == "r" && next == '#' && ident_char(after) {
                let start = i + 1;
                i = start;
                while ident_char(at(i)) {
                    i += 1;
                }
                out.push(Tok::Ident(c[start..i].iter().collect()));
            } else {
                out.push(Tok::Ident(word));
            }
        } else if ch.is_ascii_digit() {
            while ident_char(at(i)) || (at(i) == '.' && at(i + 1).is_ascii_digit()) {
                i += 1;
            }
            out.push(Tok::Num);
        } else if ch == ':' && at(i + 1) == ':' {
            out.push(Tok::Sep);
            i += 2;
        } else {
            out.push(Tok::Punct(ch));
            i += 1;
        }
    }
    out
}

/// The body of a `"..."` string starting after its opening quote, and the index after it.
fn quoted(c: &[char], mut i: usize) -> (String, usize) {
    let start = i;
    while i < c.len() && c[i] != '"' {
        i += if c[i] == '\\' { 2 } else { 1 };
    }
    (c[start..i.min(c.len())].iter().collect(), i + 1)
}

fn is(t: &[Tok], i: usize, want: &str) -> bool {
    match t.get(i) {
        Some(Tok::Ident(s)) => s == want,
        Some(Tok::Punct(p)) => want.len() == 1 && want.starts_with(*p),
        _ => false,
    }
}

/// Index after the bracket group opening at `i` (`(`, `[` or `{`).
fn skip_group(t: &[Tok], mut i: usize) -> usize {
    let mut depth = 0usize;
    while i < t.len() {
        match t[i] {
            Tok::Punct('(' | '[' | '{') => depth += 1,
            Tok::Punct(')' | ']' | '}') => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
        i += 1;
    }
    i
}

fn is_cfg_test(t: &[Tok], i: usize) -> bool {
    ["#", "[", "cfg", "(", "test", ")", "]"].iter().enumerate().all(|(k, w)| is(t, i + k, w))
}

/// Index after the item (or field, arm, statement) that carries the attribute at `i`.
fn skip_item(t: &[Tok], mut i: usize) -> usize {
    while is(t, i, "#") {
        i = skip_group(t, i + 1 + usize::from(is(t, i + 1, "!")));
    }
    if is(t, i, "pub") {
        i += 1;
        if is(t, i, "(") {
            i = skip_group(t, i);
        }
    }
    // An item with a body ends at its closing brace, or at `;` if it has none (`mod x;`,
    // `struct S;`); the keyword may come after `const`, `unsafe`, `async` or `extern "C"`.
    // A macro call ends after its group. `use`, `const`, `static`, `type` and `let` end at
    // `;`. Anything else (a field, a match arm) ends at `,` or before the closing bracket.
    const BODY: &[&str] = &["fn", "mod", "struct", "enum", "union", "trait", "impl", "macro_rules", "extern"];
    const SEMI: &[&str] = &["use", "const", "static", "type", "let"];
    let body = (0..3).any(|d| BODY.iter().any(|k| is(t, i + d, k))) || is(t, i + 1, "!");
    let item = body || SEMI.iter().any(|k| is(t, i, k));
    while i < t.len() {
        match t[i] {
            Tok::Punct(';') => return i + 1,
            Tok::Punct(',') if !item => return i + 1,
            Tok::Punct(')' | ']' | '}') if !item => return i,
            Tok::Punct('{') if body => return skip_group(t, i),
            Tok::Punct('(' | '[' | '{') => i = skip_group(t, i),
            _ => i += 1,
        }
    }
    i
}

/// Drops every `#[cfg(test)]` item; a file with `#![cfg(test)]` becomes empty.
fn strip_test_code(t: Vec<Tok>) -> Vec<Tok> {
    if is(&t, 0, "#") && is(&t, 1, "!") && is_cfg_test(&[&t[..1], &t[2..]].concat(), 0) {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(t.len());
    let mut i = 0;
    while i < t.len() {
        if is_cfg_test(&t, i) {
            i = skip_item(&t, i);
        } else {
            out.push(t[i].clone());
            i += 1;
        }
    }
    out
}

/// Whether the `use` at `i` is `pub` or `pub(crate)`, `pub(super)`, `pub(in ..)`.
fn is_pub(t: &[Tok], i: usize) -> bool {
    let pub_at = |k: usize| i >= k && is(t, i - k, "pub");
    pub_at(1) || (is(t, i.wrapping_sub(1), ")") && (3..12).any(|k| pub_at(k) && is(t, i - k + 1, "(")))
}

/// One name a `use` brings in: its full path and the name it is bound to (`*` for a glob).
#[derive(Clone, Debug, PartialEq)]
struct UseEntry {
    path: Vec<String>,
    bound: String,
}

/// Parses the use tree starting at `i` (after `use`) into entries; returns the index after it.
fn parse_use(t: &[Tok], mut i: usize, prefix: &[String], out: &mut Vec<UseEntry>) -> usize {
    let mut path = prefix.to_vec();
    if t.get(i) == Some(&Tok::Sep) {
        i += 1;
    }
    loop {
        match t.get(i) {
            Some(Tok::Punct('*')) => {
                out.push(UseEntry { path, bound: "*".into() });
                return i + 1;
            }
            Some(Tok::Punct('{')) => {
                i += 1;
                while i < t.len() && !is(t, i, "}") {
                    let before = i;
                    i = parse_use(t, i, &path, out);
                    if is(t, i, ",") || i == before {
                        i += 1;
                    }
                }
                return i + 1;
            }
            Some(Tok::Ident(s)) => {
                let in_group_self = s == "self" && !path.is_empty() && t.get(i + 1) != Some(&Tok::Sep);
                if !in_group_self {
                    path.push(s.clone());
                }
                i += 1;
                if t.get(i) == Some(&Tok::Sep) {
                    i += 1;
                    continue;
                }
                let mut bound = path.last().cloned().unwrap_or_default();
                if is(t, i, "as") {
                    if let Some(Tok::Ident(a)) = t.get(i + 1) {
                        bound = a.clone();
                    }
                    i += 2;
                }
                out.push(UseEntry { path, bound });
                return i;
            }
            _ => return i,
        }
    }
}

struct Module {
    file: usize,
    parent: Option<usize>,
    root: usize,
    /// Where `mod x;` inside this module looks for `x.rs` / `x/mod.rs`.
    dir: String,
    children: BTreeMap<String, usize>,
    items: BTreeSet<String>,
    /// `use` entries; `true` when at module level (visible to `super::` / re-export paths).
    uses: Vec<(UseEntry, bool)>,
}

/// A path to resolve: from `module`, written in the module's file.
struct Ref {
    module: usize,
    path: Vec<String>,
    /// A `use ..::*`. A public one (a re-export) is an edge labelled `*` to the module's
    /// file; a private one, edges to where each name the file takes from it is defined.
    glob: bool,
    public: bool,
}

/// A crate's root file; `lib` names it for the other crates (`sedof_core`), None for a binary.
struct Root {
    lib: Option<String>,
    file: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Res {
    Module(usize),
    Item(usize, String),
    External,
}

#[derive(Default)]
struct Graph {
    files: Vec<String>,
    modules: Vec<Module>,
    libs: BTreeMap<String, usize>,
    refs: Vec<Ref>,
    /// Every identifier in each file's code (test code left out), for private globs.
    idents: Vec<BTreeSet<String>>,
    warnings: Vec<String>,
}

const ITEM_KEYWORDS: &[&str] = &["struct", "enum", "union", "trait", "fn", "type", "const", "static", "mod"];
const FUEL: u32 = 24;

fn dir_of(path: &str) -> &str {
    path.rsplit_once('/').map_or("", |(d, _)| d)
}

fn join(dir: &str, name: &str) -> String {
    if dir.is_empty() {
        name.to_string()
    } else {
        format!("{dir}/{name}")
    }
}

impl Graph {
    fn add_module(&mut self, file: usize, parent: Option<usize>, dir: String) -> usize {
        let id = self.modules.len();
        let root = parent.map_or(id, |p| self.modules[p].root);
        let m = Module { file, parent, root, dir, children: BTreeMap::new(), items: BTreeSet::new(), uses: Vec::new() };
        self.modules.push(m);
        id
    }

    fn add_file(&mut self, path: &str, parent: Option<(usize, &str)>) -> usize {
        let file = self.files.len();
        self.files.push(path.to_string());
        self.idents.push(BTreeSet::new());
        let name = path.rsplit('/').next().unwrap_or(path);
        let dir = if parent.is_none() || name == "mod.rs" {
            dir_of(path).to_string()
        } else {
            join(dir_of(path), name.trim_end_matches(".rs"))
        };
        let m = self.add_module(file, parent.map(|p| p.0), dir);
        if let Some((p, n)) = parent {
            self.modules[p].children.insert(n.to_string(), m);
        }
        m
    }

    /// Reads the module tree of every root from `sources` (path -> text).
    fn build(sources: &BTreeMap<String, String>, roots: &[Root]) -> Graph {
        let mut g = Graph::default();
        let mut queue = VecDeque::new();
        for r in roots {
            let m = g.add_file(&r.file, None);
            if let Some(lib) = &r.lib {
                g.libs.insert(lib.clone(), m);
            }
            queue.push_back(m);
        }
        while let Some(m) = queue.pop_front() {
            let path = g.files[g.modules[m].file].clone();
            let toks = strip_test_code(lex(&sources[&path]));
            let file = g.modules[m].file;
            g.idents[file] =
                toks.iter().filter_map(|t| if let Tok::Ident(s) = t { Some(s.clone()) } else { None }).collect();
            for (parent, name, attr) in g.scan(m, &toks) {
                let declared_in = dir_of(&path);
                let dir = g.modules[parent].dir.clone();
                let candidates = match attr {
                    Some(p) => vec![join(declared_in, &p)],
                    None => vec![join(&dir, &format!("{name}.rs")), join(&dir, &format!("{name}/mod.rs"))],
                };
                match candidates.iter().find(|c| sources.contains_key(*c)) {
                    Some(found) => queue.push_back(g.add_file(found, Some((parent, &name)))),
                    None => g.warnings.push(format!("{path}: `mod {name};` has no file ({})", candidates.join(" or "))),
                }
            }
        }
        g
    }

    /// Records the items, uses, inline modules and qualified paths of one file; returns its
    /// `mod x;` declarations as (declaring module, name, `#[path]`).
    fn scan(&mut self, file_module: usize, t: &[Tok]) -> Vec<(usize, String, Option<String>)> {
        let mut decls = Vec::new();
        let mut scopes = vec![(file_module, 0usize)];
        let (mut depth, mut i) = (0usize, 0usize);
        let mut inline_next: Option<usize> = None;
        let mut path_attr: Option<String> = None;
        while i < t.len() {
            let (cur, body) = *scopes.last().unwrap_or(&(file_module, 0));
            let at_module = depth == body;
            match &t[i] {
                Tok::Punct('{') => {
                    depth += 1;
                    if let Some(m) = inline_next.take() {
                        scopes.push((m, depth));
                    }
                    i += 1;
                }
                Tok::Punct('}') => {
                    if scopes.len() > 1 && body == depth {
                        scopes.pop();
                    }
                    depth = depth.saturating_sub(1);
                    i += 1;
                }
                Tok::Punct('#') if at_module && is(t, i + 1, "[") && is(t, i + 2, "path") && is(t, i + 3, "=") => {
                    if let Some(Tok::Str(p)) = t.get(i + 4) {
                        path_attr = Some(p.clone());
                    }
                    i = skip_group(t, i + 1);
                }
                Tok::Ident(w) if w == "use" => {
                    let public = is_pub(t, i);
                    let mut entries = Vec::new();
                    i = parse_use(t, i + 1, &[], &mut entries);
                    for e in entries {
                        self.refs.push(Ref { module: cur, path: e.path.clone(), glob: e.bound == "*", public });
                        self.modules[cur].uses.push((e, at_module));
                    }
                }
                Tok::Ident(w) if at_module && (ITEM_KEYWORDS.contains(&w.as_str()) || w == "macro_rules") => {
                    let name_at = if w == "macro_rules" { i + 2 } else { i + 1 };
                    if let Some(Tok::Ident(name)) = t.get(name_at) {
                        if !matches!(name.as_str(), "fn" | "_") {
                            self.modules[cur].items.insert(name.clone());
                        }
                        if w == "mod" && is(t, i + 2, ";") {
                            decls.push((cur, name.clone(), path_attr.take()));
                        } else if w == "mod" && is(t, i + 2, "{") {
                            let dir = join(&self.modules[cur].dir, name);
                            let m = self.add_module(self.modules[cur].file, Some(cur), dir);
                            self.modules[cur].children.insert(name.clone(), m);
                            inline_next = Some(m);
                        }
                    }
                    if w != "mod" {
                        path_attr = None;
                    }
                    i += 1;
                }
                Tok::Ident(first) => {
                    let mut path = vec![first.clone()];
                    i += 1;
                    while t.get(i) == Some(&Tok::Sep) {
                        match t.get(i + 1) {
                            Some(Tok::Ident(s)) => path.push(s.clone()),
                            _ => break,
                        }
                        i += 2;
                    }
                    if path.len() > 1 {
                        self.refs.push(Ref { module: cur, path, glob: false, public: false });
                    }
                }
                Tok::Sep => {
                    // `::std::x` is always external: skip the whole path.
                    i += 1;
                    while matches!(t.get(i), Some(Tok::Ident(_) | Tok::Sep)) {
                        i += 1;
                    }
                }
                _ => i += 1,
            }
        }
        decls
    }

    /// What `path`, written in module `from`, names.
    fn resolve(&self, from: usize, path: &[String], local: bool, fuel: u32) -> Res {
        if fuel == 0 || path.is_empty() {
            return Res::External;
        }
        let (start, rest) = match path[0].as_str() {
            "crate" => (self.modules[from].root, &path[1..]),
            "self" => (from, &path[1..]),
            "super" => {
                let mut m = from;
                let mut k = 0;
                while path.get(k).is_some_and(|s| s == "super") {
                    match self.modules[m].parent {
                        Some(p) => m = p,
                        None => return Res::External,
                    }
                    k += 1;
                }
                (m, &path[k..])
            }
            first => match (self.libs.get(first), self.lookup(from, first, local, fuel - 1)) {
                (_, Some(Res::Module(m))) | (Some(&m), None) => (m, &path[1..]),
                (_, Some(other)) => return other,
                (None, None) => return Res::External,
            },
        };
        let mut res = Res::Module(start);
        for seg in rest {
            match res {
                Res::Module(m) => {
                    res = self.lookup(m, seg, false, fuel - 1).unwrap_or(Res::Item(self.modules[m].file, seg.clone()))
                }
                _ => break,
            }
        }
        res
    }

    /// `name` inside module `m`: a child module, an item, or what one of its uses brings in.
    /// `local` also counts uses inside function bodies (for paths written in `m` itself).
    fn lookup(&self, m: usize, name: &str, local: bool, fuel: u32) -> Option<Res> {
        let module = &self.modules[m];
        if let Some(&child) = module.children.get(name) {
            return Some(Res::Module(child));
        }
        if module.items.contains(name) {
            return Some(Res::Item(module.file, name.to_string()));
        }
        if fuel == 0 {
            return None;
        }
        let visible = module.uses.iter().filter(|(_, level)| *level || local).map(|(e, _)| e);
        if let Some(e) = visible.clone().find(|e| e.bound == name) {
            return Some(self.resolve(m, &e.path, false, fuel - 1));
        }
        for e in visible.filter(|e| e.bound == "*") {
            if let Res::Module(g) = self.resolve(m, &e.path, false, fuel - 1) {
                if let Some(found) = self.lookup(g, name, false, fuel - 1) {
                    return Some(found);
                }
            }
        }
        None
    }

    /// File-to-file edges with the names that make each one.
    fn edges(&self) -> BTreeMap<(usize, usize), BTreeSet<String>> {
        let mut edges: BTreeMap<(usize, usize), BTreeSet<String>> = BTreeMap::new();
        for r in &self.refs {
            let from = self.modules[r.module].file;
            let targets = match self.resolve(r.module, &r.path, true, FUEL) {
                Res::Module(g) if r.glob && !r.public => self.glob_uses(r.module, g),
                Res::Module(m) if r.glob => vec![(self.modules[m].file, "*".to_string())],
                Res::Module(m) => vec![(self.modules[m].file, r.path.last().cloned().unwrap_or_default())],
                Res::Item(f, n) => vec![(f, n)],
                Res::External => continue,
            };
            for (to, name) in targets.into_iter().filter(|(to, _)| *to != from) {
                edges.entry((from, to)).or_default().insert(name);
            }
        }
        edges
    }

    /// What a private `use g::*` in module `m` brings into use: each identifier of m's file
    /// that `g` provides, unless m defines or imports that name itself (which wins over a glob).
    fn glob_uses(&self, m: usize, g: usize) -> Vec<(usize, String)> {
        let module = &self.modules[m];
        let own = |id: &str| {
            module.items.contains(id)
                || module.children.contains_key(id)
                || module.uses.iter().any(|(e, _)| e.bound == id)
        };
        let provided = |id: &String| match self.lookup(g, id, false, FUEL) {
            Some(Res::Module(c)) => Some((self.modules[c].file, id.clone())),
            Some(Res::Item(f, n)) => Some((f, n)),
            _ => None,
        };
        self.idents[module.file].iter().filter(|id| !own(id)).filter_map(provided).collect()
    }
}

/// Strongly connected components with more than one file (Tarjan), each sorted.
fn cycles(n: usize, edges: &BTreeMap<(usize, usize), BTreeSet<String>>) -> Vec<Vec<usize>> {
    struct State<'a> {
        adj: Vec<Vec<usize>>,
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        stack: Vec<usize>,
        on_stack: Vec<bool>,
        next: usize,
        out: &'a mut Vec<Vec<usize>>,
    }
    fn visit(s: &mut State, v: usize) {
        s.index[v] = Some(s.next);
        s.low[v] = s.next;
        s.next += 1;
        s.stack.push(v);
        s.on_stack[v] = true;
        for w in s.adj[v].clone() {
            match s.index[w] {
                None => {
                    visit(s, w);
                    s.low[v] = s.low[v].min(s.low[w]);
                }
                Some(iw) if s.on_stack[w] => s.low[v] = s.low[v].min(iw),
                _ => {}
            }
        }
        if Some(s.low[v]) == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack[w] = false;
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut adj = vec![Vec::new(); n];
    for &(a, b) in edges.keys() {
        adj[a].push(b);
    }
    let mut out = Vec::new();
    let mut s = State {
        adj,
        index: vec![None; n],
        low: vec![0; n],
        stack: vec![],
        on_stack: vec![false; n],
        next: 0,
        out: &mut out,
    };
    for v in 0..n {
        if s.index[v].is_none() {
            visit(&mut s, v);
        }
    }
    out.sort();
    out
}

/// The shortest cycle through the files of `comp` (breadth-first from each), as a closed walk.
fn shortest_cycle(comp: &[usize], edges: &BTreeMap<(usize, usize), BTreeSet<String>>) -> Vec<usize> {
    let mut best: Vec<usize> = Vec::new();
    for &s in comp {
        let mut prev: BTreeMap<usize, usize> = BTreeMap::new();
        let mut queue = VecDeque::from([s]);
        'bfs: while let Some(v) = queue.pop_front() {
            for &(_, w) in edges.range((v, 0)..(v + 1, 0)).map(|(k, _)| k) {
                if !comp.contains(&w) || prev.contains_key(&w) {
                    continue;
                }
                prev.insert(w, v);
                if w == s {
                    break 'bfs;
                }
                queue.push_back(w);
            }
        }
        if prev.contains_key(&s) {
            let mut walk = vec![s];
            let mut v = prev[&s];
            while v != s {
                walk.push(v);
                v = prev[&v];
            }
            walk.push(s);
            walk.reverse();
            if best.is_empty() || walk.len() < best.len() {
                best = walk;
            }
        }
    }
    best
}

/// `a -> b: Name, Other` for one edge.
fn edge_line(g: &Graph, (a, b): (usize, usize), names: &BTreeSet<String>) -> String {
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    format!("{} -> {}: {}", g.files[a], g.files[b], names.join(", "))
}

/// The printed report and whether the tree is free of cycles.
fn report(g: &Graph, list_edges: bool) -> (String, bool) {
    let edges = g.edges();
    let found = cycles(g.files.len(), &edges);
    let mut out = String::new();
    if list_edges {
        for (&edge, names) in &edges {
            out += &format!("{}\n", edge_line(g, edge, names));
        }
    }
    let counts = format!("{} files, {} edges", g.files.len(), edges.len());
    if found.is_empty() {
        out += &format!("import cycles: none ({counts})\n");
        return (out, true);
    }
    out += &format!("import cycles: {} found ({counts})\n", found.len());
    for (k, comp) in found.iter().enumerate() {
        out += &format!("\ncycle {}: {} files use each other\n", k + 1, comp.len());
        for &f in comp {
            out += &format!("  {}\n", g.files[f]);
        }
        let walk = shortest_cycle(comp, &edges);
        let shown: Vec<&str> = walk.iter().map(|&f| g.files[f].as_str()).collect();
        out += &format!("  shortest: {}\n", shown.join(" -> "));
        for pair in walk.windows(2) {
            out += &format!("    {}\n", edge_line(g, (pair[0], pair[1]), &edges[&(pair[0], pair[1])]));
        }
        out += "  every use inside the component:\n";
        for (&(a, b), names) in &edges {
            if comp.contains(&a) && comp.contains(&b) {
                out += &format!("    {}\n", edge_line(g, (a, b), names));
            }
        }
    }
    (out, false)
}

/// `name = "..."` of the `[package]` section, with `-` turned into `_`.
fn package_name(manifest: &str) -> Option<String> {
    let mut in_package = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            in_package = line == "[package]";
        } else if let Some(v) = line.strip_prefix("name").map(str::trim).and_then(|v| v.strip_prefix('=')) {
            if in_package {
                return Some(v.trim().trim_matches('"').replace('-', "_"));
            }
        }
    }
    None
}

fn read_rs_files(dir: &Path, into: &mut BTreeMap<String, String>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            read_rs_files(&path, into)?;
        } else if path.extension().is_some_and(|e| e == "rs") {
            let key = path.to_string_lossy().replace('\\', "/");
            into.insert(key.trim_start_matches("./").to_string(), std::fs::read_to_string(&path)?);
        }
    }
    Ok(())
}

/// The crate roots and source files of the package in `.` and of every `crates/*`.
fn workspace() -> Result<(BTreeMap<String, String>, Vec<Root>), String> {
    let mut packages = vec![String::new()];
    if let Ok(dirs) = std::fs::read_dir("crates") {
        let mut found: Vec<String> =
            dirs.flatten().map(|d| format!("crates/{}", d.file_name().to_string_lossy())).collect();
        found.sort();
        packages.extend(found);
    }
    let (mut sources, mut roots) = (BTreeMap::new(), Vec::new());
    for pkg in packages {
        let src = join(&pkg, "src");
        let Ok(manifest) = std::fs::read_to_string(join(&pkg, "Cargo.toml")) else { continue };
        let (Some(name), true) = (package_name(&manifest), Path::new(&src).is_dir()) else { continue };
        read_rs_files(Path::new(&src), &mut sources).map_err(|e| format!("reading {src}: {e}"))?;
        let lib = join(&src, "lib.rs");
        if sources.contains_key(&lib) {
            roots.push(Root { lib: Some(name), file: lib });
        }
        let bins = sources.keys().filter(|p| **p == join(&src, "main.rs") || dir_of(p) == join(&src, "bin"));
        roots.extend(bins.map(|p| Root { lib: None, file: p.clone() }).collect::<Vec<_>>());
    }
    if roots.is_empty() {
        return Err("no crate roots found: run from the workspace root".into());
    }
    Ok((sources, roots))
}

fn main() -> ExitCode {
    let mut list_edges = false;
    for arg in std::env::args().skip(1) {
        match arg.as_str() {
            "--edges" => list_edges = true,
            "-h" | "--help" => {
                println!("usage: ci-imports [--edges]   (run from the workspace root; --edges lists every edge)");
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("imports: unknown argument `{other}` (the only option is --edges)");
                return ExitCode::from(2);
            }
        }
    }
    let (sources, roots) = match workspace() {
        Ok(w) => w,
        Err(e) => {
            eprintln!("imports: {e}");
            return ExitCode::from(2);
        }
    };
    let g = Graph::build(&sources, &roots);
    for w in &g.warnings {
        eprintln!("warning: {w}");
    }
    let (text, clean) = report(&g, list_edges);
    print!("{text}");
    if clean {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree from (path, text) pairs; every `NAME/src/lib.rs` is the root of crate `NAME`.
    fn graph(files: &[(&str, &str)]) -> Graph {
        let sources = files.iter().map(|(p, t)| (p.to_string(), t.to_string())).collect();
        let roots: Vec<Root> = files
            .iter()
            .filter(|(p, _)| p.ends_with("/src/lib.rs"))
            .map(|(p, _)| Root { lib: Some(p.split('/').next().unwrap().to_string()), file: p.to_string() })
            .collect();
        Graph::build(&sources, &roots)
    }

    /// Every edge as `from -> to: names`, with the `demo/src/` prefix left off.
    fn edges(g: &Graph) -> Vec<String> {
        g.edges().iter().map(|(&e, names)| edge_line(g, e, names).replace("demo/src/", "")).collect()
    }

    fn entry(path: &str, bound: &str) -> UseEntry {
        UseEntry { path: path.split("::").map(String::from).collect(), bound: bound.into() }
    }

    #[test]
    fn grouped_nested_renamed_and_glob_uses_are_parsed() {
        let t = lex("use crate::{a::{A, b::{self, B as Bee}}, c::*,\n    d::D,};");
        let mut out = Vec::new();
        let end = parse_use(&t, 1, &[], &mut out);
        assert_eq!(t.get(end), Some(&Tok::Punct(';')));
        assert_eq!(
            out,
            vec![
                entry("crate::a::A", "A"),
                entry("crate::a::b", "b"),
                entry("crate::a::b::B", "Bee"),
                entry("crate::c", "*"),
                entry("crate::d::D", "D"),
            ]
        );
    }

    #[test]
    fn uses_and_qualified_paths_become_edges_to_the_defining_files() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;\nmod b;\nmod c;\npub mod d;\nmod user;"),
            ("demo/src/a.rs", "pub struct A;"),
            ("demo/src/b.rs", "pub struct B;\npub fn make() {}"),
            ("demo/src/c.rs", "pub trait C {}"),
            ("demo/src/d.rs", "pub mod code { pub const OK: u8 = 0; }"),
            (
                "demo/src/user.rs",
                "use crate::{\n    a::A,\n    b::{self, B as Bee},\n};\nuse super::c::*;\nuse std::fmt;\n\
                 fn f(_: &dyn fmt::Debug, _: &dyn C) -> u8 { b::make(); crate::d::code::OK }",
            ),
        ]);
        assert_eq!(g.files.len(), 6);
        assert_eq!(
            edges(&g),
            vec!["user.rs -> a.rs: A", "user.rs -> b.rs: B, b, make", "user.rs -> c.rs: C", "user.rs -> d.rs: OK"]
        );
    }

    #[test]
    fn reexports_are_followed_to_the_file_that_defines_the_name() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod shapes;\nmod user;"),
            (
                "demo/src/shapes/mod.rs",
                "mod circle;\nmod square;\npub use circle::Circle as Round;\npub use square::*;",
            ),
            ("demo/src/shapes/circle.rs", "pub struct Circle;"),
            ("demo/src/shapes/square.rs", "pub struct Square;"),
            ("demo/src/user.rs", "use crate::shapes::{Round, Square};"),
        ]);
        assert_eq!(
            edges(&g),
            vec![
                "shapes/mod.rs -> shapes/circle.rs: Circle",
                "shapes/mod.rs -> shapes/square.rs: *",
                "user.rs -> shapes/circle.rs: Circle",
                "user.rs -> shapes/square.rs: Square",
            ]
        );
        assert!(report(&g, false).1);
    }

    #[test]
    fn a_private_glob_is_a_use_of_each_name_taken_from_it() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod shapes;\nmod user;\nmod other;"),
            ("demo/src/shapes/mod.rs", "mod circle;\nmod square;\npub use circle::Circle;\npub(crate) use square::*;"),
            ("demo/src/shapes/circle.rs", "pub struct Circle;"),
            ("demo/src/shapes/square.rs", "pub struct Square;\npub struct Unused;"),
            // `Circle` is defined here, so the glob's `Circle` is not the one used.
            ("demo/src/user.rs", "use crate::shapes::*;\nstruct Circle;\nfn f(_: Square, _: Circle) {}"),
            ("demo/src/other.rs", "use crate::shapes::*;\nfn g(_: Circle) {}"),
        ]);
        assert_eq!(
            edges(&g),
            vec![
                "shapes/mod.rs -> shapes/circle.rs: Circle",
                "shapes/mod.rs -> shapes/square.rs: *",
                "user.rs -> shapes/square.rs: Square",
                "other.rs -> shapes/circle.rs: Circle",
            ]
        );
        let t = lex("pub use a::B; pub(crate) use c::D; pub(in crate::x) use e::F; use g::H;");
        let uses: Vec<bool> = (0..t.len()).filter(|&i| is(&t, i, "use")).map(|i| is_pub(&t, i)).collect();
        assert_eq!(uses, vec![true, true, true, false]);
    }

    #[test]
    fn a_two_file_cycle_is_reported_with_the_names_on_each_edge() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;\nmod b;"),
            ("demo/src/a.rs", "use crate::b::B;\npub struct A;"),
            ("demo/src/b.rs", "pub struct B;\nfn f() { let _ = crate::a::A; }"),
        ]);
        let (text, clean) = report(&g, false);
        assert!(!clean);
        assert!(text.starts_with("import cycles: 1 found (3 files, 2 edges)\n"), "{text}");
        assert!(text.contains("  shortest: demo/src/a.rs -> demo/src/b.rs -> demo/src/a.rs\n"), "{text}");
        assert!(
            text.contains("    demo/src/a.rs -> demo/src/b.rs: B\n    demo/src/b.rs -> demo/src/a.rs: A\n"),
            "{text}"
        );
    }

    #[test]
    fn a_three_file_cycle_is_one_component_without_its_bystanders() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;\nmod b;\nmod c;\nmod d;"),
            ("demo/src/a.rs", "pub struct A;\nfn f() { super::b::B; }"),
            ("demo/src/b.rs", "pub struct B;\nuse crate::c::C;"),
            ("demo/src/c.rs", "pub struct C;\nuse super::a::A;"),
            ("demo/src/d.rs", "use crate::a::A;"),
        ]);
        let e = g.edges();
        let found = cycles(g.files.len(), &e);
        assert_eq!(found.len(), 1);
        let names: Vec<&str> = found[0].iter().map(|&f| g.files[f].as_str()).collect();
        assert_eq!(names, vec!["demo/src/a.rs", "demo/src/b.rs", "demo/src/c.rs"]);
        let walk: Vec<&str> = shortest_cycle(&found[0], &e).iter().map(|&f| g.files[f].as_str()).collect();
        assert_eq!(walk, vec!["demo/src/a.rs", "demo/src/b.rs", "demo/src/c.rs", "demo/src/a.rs"]);
    }

    #[test]
    fn the_shortest_cycle_is_picked_inside_a_component() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;\nmod b;\nmod c;"),
            ("demo/src/a.rs", "pub struct A;\nuse crate::b::B;"),
            ("demo/src/b.rs", "pub struct B;\nuse crate::c::C;"),
            ("demo/src/c.rs", "pub struct C;\nuse crate::a::A;\nuse crate::b::B;"),
        ]);
        let e = g.edges();
        let found = cycles(g.files.len(), &e);
        let walk: Vec<&str> = shortest_cycle(&found[0], &e).iter().map(|&f| g.files[f].as_str()).collect();
        assert_eq!(walk, vec!["demo/src/b.rs", "demo/src/c.rs", "demo/src/b.rs"]);
    }

    #[test]
    fn a_one_way_tree_behind_a_facade_passes() {
        let g = graph(&[
            ("demo/src/lib.rs", "pub mod run;\npub mod types;\npub use run::start;\npub use types::Sink;"),
            ("demo/src/types.rs", "pub trait Sink {}"),
            ("demo/src/run/mod.rs", "mod driver;\npub use driver::start;"),
            (
                "demo/src/run/driver.rs",
                "use crate::types::Sink;\nuse super::step;\npub fn start(_: &dyn Sink) { step::once(); }",
            ),
            ("demo/src/run/step.rs", "pub fn once() {}"),
        ]);
        // `mod step;` is missing from run/mod.rs on purpose: an undeclared file is not read.
        assert_eq!(g.files.len(), 4);
        let g = graph(&[
            ("demo/src/lib.rs", "pub mod run;\npub mod types;\npub use run::start;\npub use types::Sink;"),
            ("demo/src/types.rs", "pub trait Sink {}"),
            ("demo/src/run/mod.rs", "mod driver;\nmod step;\npub use driver::start;"),
            (
                "demo/src/run/driver.rs",
                "use crate::types::Sink;\nuse super::step;\npub fn start(_: &dyn Sink) { step::once(); }",
            ),
            ("demo/src/run/step.rs", "pub fn once() {}"),
        ]);
        let (text, clean) = report(&g, false);
        assert!(clean, "{text}");
        assert_eq!(text, "import cycles: none (5 files, 5 edges)\n");
        assert!(edges(&g).contains(&"run/driver.rs -> run/step.rs: once, step".to_string()), "{:?}", edges(&g));
        assert!(edges(&g).contains(&"lib.rs -> run/driver.rs: start".to_string()), "{:?}", edges(&g));
    }

    #[test]
    fn a_mod_rs_that_defines_for_its_children_and_reexports_one_is_a_cycle() {
        let g = graph(&[
            ("demo/src/lib.rs", "pub mod integrate;"),
            ("demo/src/integrate/mod.rs", "mod driver;\npub use driver::run;\npub trait Sink {}"),
            ("demo/src/integrate/driver.rs", "use super::Sink;\npub fn run(_: &dyn Sink) {}"),
        ]);
        let (text, clean) = report(&g, false);
        assert!(!clean);
        assert!(text.contains("demo/src/integrate/driver.rs -> demo/src/integrate/mod.rs: Sink"), "{text}");
    }

    #[test]
    fn test_code_is_left_out() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;\nmod b;\nmod c;"),
            ("demo/src/a.rs", "use crate::b::B;\npub struct A;"),
            (
                "demo/src/b.rs",
                "pub struct B;\n#[cfg(test)]\nmod tests {\n    use crate::a::A;\n    #[test]\n    fn t() { let _ = A; }\n}\n\
                 #[cfg(test)]\nmod helpers;\n#[cfg(test)]\npub(crate) fn helper() -> crate::a::A { crate::a::A }\n\
                 #[cfg(test)]\nuse crate::a::{A as _};\n#[cfg(test)]\nconst fn zero() -> u8 { 0 }\n\
                 #[cfg(test)]\nthread_local! { static X: crate::a::A = crate::a::A; }\n\
                 pub struct After {\n    #[cfg(test)]\n    probe: crate::a::A,\n    pub kept: u8,\n}",
            ),
            ("demo/src/b/helpers.rs", "use crate::a::A;"),
            ("demo/src/c.rs", "#![cfg(test)]\nuse crate::a::A;"),
        ]);
        assert_eq!(g.files.len(), 4);
        assert!(g.modules.iter().any(|m| m.items.contains("After")));
        assert_eq!(edges(&g), vec!["a.rs -> b.rs: B"]);
        assert!(report(&g, false).1);
        assert!(strip_test_code(lex("#![cfg(test)]\nuse crate::a::A;")).is_empty());
        let fields = strip_test_code(lex("struct S { #[cfg(test)] probe: [u8; 2], kept: u8 }"));
        assert!(fields.contains(&Tok::Ident("kept".into())) && !fields.contains(&Tok::Ident("probe".into())));
    }

    #[test]
    fn comments_strings_chars_and_lifetimes_hide_no_paths() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;\nmod b;"),
            (
                "demo/src/a.rs",
                "// use crate::b::B;\n/* crate::b::B /* nested */ crate::b::B */\n/// crate::b::B\n\
                 const S: &str = \"crate::b::B \\\" crate::b::B\";\nconst R: &str = r#\"crate::b::B \" crate::b::B\"#;\n\
                 const Q: char = '\\'';\nconst BY: u8 = b'\"';\nfn f<'a>(x: &'a str) -> &'a str { x }\npub struct A;",
            ),
            ("demo/src/b.rs", "pub struct B;\nuse crate::a::A;"),
        ]);
        assert_eq!(edges(&g), vec!["b.rs -> a.rs: A"]);
    }

    #[test]
    fn paths_into_other_crates_resolve_and_external_ones_are_skipped() {
        let g = graph(&[
            ("demo/src/lib.rs", "mod a;"),
            (
                "demo/src/a.rs",
                "use other::x::X;\nuse serde_json::Value;\nfn f() { other::x::make(); std::process::exit(0); }",
            ),
            ("other/src/lib.rs", "pub mod x;"),
            ("other/src/x.rs", "pub struct X;\npub fn make() {}"),
        ]);
        assert_eq!(edges(&g), vec!["a.rs -> other/src/x.rs: X, make"]);
    }

    #[test]
    fn path_attributes_and_missing_files() {
        let g = graph(&[
            ("demo/src/lib.rs", "#[path = \"elsewhere/impl.rs\"]\nmod a;\nmod gone;"),
            ("demo/src/elsewhere/impl.rs", "pub struct A;"),
        ]);
        assert_eq!(g.files, vec!["demo/src/lib.rs", "demo/src/elsewhere/impl.rs"]);
        assert_eq!(g.warnings.len(), 1);
        assert!(g.warnings[0].contains("`mod gone;` has no file (demo/src/gone.rs or demo/src/gone/mod.rs)"));
    }

    #[test]
    fn package_names_come_from_the_package_section() {
        let manifest =
            "[workspace]\nmembers = [\"crates/*\"]\n\n[package]\nname = \"sedof-core\"\n\n[[bin]]\nname = \"x\"\n";
        assert_eq!(package_name(manifest).as_deref(), Some("sedof_core"));
        assert_eq!(package_name("[workspace]\nmembers = []\n"), None);
    }
}
