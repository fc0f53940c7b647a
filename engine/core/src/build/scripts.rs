//! Scripts in the build: parsing and binding a node's script when the builder meets it, then,
//! once every key of the tree is known, resolving its bare names, checking its types and
//! putting it in place (`check_deferred`).

use super::*;

impl Builder<'_> {
    /// Parses a script or condition and binds its `{key}`s; a syntax error is reported at
    /// the field.
    pub(super) fn program(
        &mut self,
        def: &NodeDef,
        path: &str,
        field: &str,
        text: &str,
        scope: usize,
        mode: Mode,
    ) -> Option<Program> {
        match expr::parse(text, mode) {
            Ok(mut p) => {
                p.bind_keys(&mut ScopeResolve {
                    b: self,
                    scope,
                    who: String::new(),
                });
                Some(p)
            }
            Err(e) => {
                self.push_error(BuildError {
                    source: def.source,
                    field: Some(field.to_string()),
                    at_key: false,
                    path: path.to_string(),
                    message: e.located_message(text),
                    help: e.help.clone(),
                    text_span: Some(e.span.range()),
                });
                None
            }
        }
    }

    /// Resolves a deferred script's bare names, checks its types and puts it in place.
    pub(super) fn finish_script(
        &mut self,
        node: NodeId,
        field: &str,
        scope: usize,
        mut prog: Program,
        site: ScriptSite,
    ) {
        let who = format!("`{field}` of `{}`", self.tree.info[node.index()].path);
        let res = prog.resolve(&mut ScopeResolve {
            b: self,
            scope,
            who,
        });
        if let Err(errors) = res {
            let info = &self.tree.info[node.index()];
            let (source, path) = (info.source, info.path.clone());
            for e in errors {
                self.push_error(BuildError {
                    source,
                    field: Some(field.to_string()),
                    at_key: false,
                    path: path.clone(),
                    message: e.located_message(prog.text()),
                    help: e.help,
                    text_span: Some(e.span.range()),
                });
            }
            return;
        }
        match site {
            ScriptSite::Guard(g, kind) => {
                let guards = &mut self.tree.guards[g];
                match kind {
                    GuardKind::FailureIf => guards.failure_if = Some(prog.into_condition()),
                    GuardKind::SuccessIf => guards.success_if = Some(prog.into_condition()),
                    GuardKind::SkipIf => guards.skip_if = Some(prog.into_condition()),
                    GuardKind::While => guards.while_ = Some(prog.into_condition()),
                    GuardKind::OnSuccess => guards.on_success = Some(prog.into_script()),
                    GuardKind::OnFailure => guards.on_failure = Some(prog.into_script()),
                    GuardKind::Post => guards.post = Some(prog.into_script()),
                    GuardKind::OnHalted => guards.on_halted = Some(prog.into_script()),
                }
            }
            ScriptSite::Condition => {
                self.tree.nodes[node.index()].state = NodeState::Check {
                    cond: prog.into_condition(),
                }
            }
            ScriptSite::Precondition => {
                if let NodeState::Precondition { cond, .. } =
                    &mut self.tree.nodes[node.index()].state
                {
                    *cond = prog.into_condition();
                }
            }
            ScriptSite::Script => {
                self.tree.nodes[node.index()].state = NodeState::Script {
                    script: prog.into_script(),
                }
            }
        }
    }

    /// The slot of a key this scope already uses (or, with autoremap, its parent does).
    fn known(&mut self, scope: usize, key: &str) -> Option<SlotId> {
        if let Some(&id) = self.scopes[scope].map.get(key) {
            return Some(id);
        }
        let s = &self.scopes[scope];
        if s.autoremap
            && let Some(p) = s.parent
            && let Some(id) = self.known(p, key)
        {
            self.scopes[scope].map.insert(key.to_string(), id);
            return Some(id);
        }
        None
    }

    /// The keys a scope can see by name, for "did you mean".
    fn visible_keys(&self, scope: usize) -> Vec<String> {
        let mut out: Vec<String> = self.scopes[scope].map.keys().cloned().collect();
        if self.scopes[scope].autoremap
            && let Some(p) = self.scopes[scope].parent
        {
            out.extend(self.visible_keys(p));
        }
        out
    }

    /// The library's `enums:` join the registry's; one name with two values is an error.
    pub(super) fn merge_enums(&mut self) {
        for (name, v) in &self.lib.enums {
            match self.enums.insert(name.clone(), *v) {
                Some(old) if old != *v => self.push_error(BuildError {
                    source: SourceRef::default(),
                    field: None,
                    at_key: false,
                    path: String::new(),
                    message: format!("enum `{name}` is {old} and {v}"),
                    help: Some("give each enum name one value".into()),
                    text_span: None,
                }),
                _ => {}
            }
        }
    }
}

/// The builder seen from one node's scope, for the script language's name resolution.
struct ScopeResolve<'b, 'a> {
    b: &'b mut Builder<'a>,
    scope: usize,
    /// Who types an entry by assigning it, for conflict messages.
    who: String,
}

impl expr::Resolve for ScopeResolve<'_, '_> {
    fn enum_value(&self, name: &str) -> Option<i64> {
        self.b.enums.get(name).copied()
    }
    fn known(&mut self, key: &str) -> Option<SlotId> {
        self.b.known(self.scope, key)
    }
    fn key(&mut self, key: &str) -> SlotId {
        self.b.lookup(self.scope, key)
    }
    fn root_key(&mut self, key: &str) -> SlotId {
        self.b.lookup(0, key)
    }
    fn known_root(&mut self, key: &str) -> Option<SlotId> {
        self.b.known(0, key)
    }
    fn candidates(&self) -> Vec<String> {
        let mut c = self.b.visible_keys(self.scope);
        c.extend(self.b.enums.keys().cloned());
        c
    }
    fn slot_type(&self, slot: SlotId) -> ValueType {
        self.b.tree.blackboard.entry_type(slot)
    }
    fn slot_name(&self, slot: SlotId) -> String {
        self.b.tree.blackboard.entry_name(slot).to_string()
    }
    fn assign_type(&mut self, slot: SlotId, ty: ValueType) -> Result<(), String> {
        self.b.unify(slot, ty, self.who.clone())
    }
}
