//! Binding a node's ports and guards to literals or blackboard slots, and the type checks
//! deferred until every use of a key is known.

use super::*;

impl Builder<'_> {
    pub(super) fn bind_ports(
        &mut self,
        id: NodeId,
        def: &NodeDef,
        kind: &NodeKind,
        scope: usize,
        is_subtree: bool,
    ) {
        let path = self.tree.info[id.index()].path.clone();
        let mut bound: Vec<Option<PortBinding>> = vec![None; kind.ports.len()];
        let mut shown = Vec::new();
        // Ports a misspelling was matched to: their "missing" error would only repeat it.
        let mut suggested: Vec<String> = Vec::new();
        for (name, lit) in &def.ports {
            let Some(i) = kind.ports.iter().position(|p| &p.name == name) else {
                if is_subtree {
                    continue; // a remapping, handled by instantiate_subtree
                }
                let names = kind.ports.iter().map(|p| p.name.as_str());
                let help = match did_you_mean(
                    name,
                    names.clone().chain(RESERVED_FIELDS.iter().copied()),
                ) {
                    Some(s) => {
                        let h = format!("did you mean `{s}`?");
                        suggested.push(s);
                        h
                    }
                    None if kind.ports.is_empty() => format!("`{}` has no ports", kind.name),
                    None => format!(
                        "`{}` has ports: {}",
                        kind.name,
                        names.collect::<Vec<_>>().join(", ")
                    ),
                };
                self.err_key(
                    def,
                    &path,
                    name,
                    format!("`{}` has no port `{name}`", kind.name),
                    help,
                );
                continue;
            };
            let spec = &kind.ports[i];
            shown.push((name.clone(), literal_text(lit)));
            match self.bind_one(def, spec, lit, scope, &path) {
                Some(b) => bound[i] = Some(b),
                None => bound[i] = Some(PortBinding::Unset),
            }
        }
        for (i, spec) in kind.ports.iter().enumerate() {
            if bound[i].is_some() {
                continue;
            }
            bound[i] = Some(match &spec.default {
                PortDefault::Literal(l) => match Value::from_literal(l, spec.ty) {
                    Ok(v) => PortBinding::Literal(v),
                    Err(_) => PortBinding::Unset, // checked at registration
                },
                PortDefault::Key(k) => {
                    let slot = self.lookup(scope, k);
                    let who = format!("the default of port `{}` of `{path}`", spec.name);
                    if let Err(m) = self.unify(slot, spec.ty, who) {
                        self.err(def, &path, Some(&spec.name), m, None);
                    }
                    PortBinding::Entry(slot)
                }
                PortDefault::Optional => PortBinding::Unset,
                PortDefault::Required if suggested.contains(&spec.name) => PortBinding::Unset,
                PortDefault::Required => {
                    let doc = if spec.doc.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", spec.doc)
                    };
                    self.err(
                        def,
                        &path,
                        None,
                        format!(
                            "`{}` needs port `{}` ({}){doc}",
                            kind.name, spec.name, spec.ty
                        ),
                        Some(format!("add `{}: <value or {{key}}>`", spec.name)),
                    );
                    PortBinding::Unset
                }
            });
        }
        let arm = kind
            .ports
            .iter()
            .find(|p| p.constraints.names_arm)
            .and_then(|p| match shown.iter().find(|(name, _)| *name == p.name) {
                Some((_, text)) => Some(text.clone()),
                None => match &p.default {
                    PortDefault::Literal(l) => Some(literal_text(l)),
                    PortDefault::Key(k) => Some(format!("{{{k}}}")),
                    PortDefault::Optional | PortDefault::Required => None,
                },
            });
        let info = &mut self.tree.info[id.index()];
        info.ports = shown;
        info.arm = arm;
        self.tree
            .bindings
            .extend(bound.into_iter().map(|b| b.unwrap_or(PortBinding::Unset)));
    }

    pub(super) fn bind_one(
        &mut self,
        def: &NodeDef,
        spec: &PortSpec,
        lit: &Literal,
        scope: usize,
        path: &str,
    ) -> Option<PortBinding> {
        // A literal-only port (a Check's condition text): `{done}` there is text, not a binding.
        if let Literal::Str(s) = lit
            && !spec.literal_only
            && let Some(key) = parse_key_ref(s)
        {
            if !is_valid_key(key) {
                self.err(
                    def,
                    path,
                    Some(&spec.name),
                    format!("`{key}` is not a valid blackboard key"),
                    Some("keys are letters, digits, `_` and `.`, starting with a letter; `{=}` means the port's own name".into()),
                );
                return None;
            }
            let key = if key == "=" { spec.name.as_str() } else { key };
            let slot = self.lookup(scope, key);
            let who = format!("port `{}` of `{path}`", spec.name);
            if let Err(m) = self.unify(slot, spec.ty, who) {
                self.err(
                    def,
                    path,
                    Some(&spec.name),
                    m,
                    Some("one key holds one type; use another key".into()),
                );
            }
            return Some(PortBinding::Entry(slot));
        }
        if spec.direction == PortDirection::Output {
            self.err(
                def,
                path,
                Some(&spec.name),
                format!(
                    "output port `{}` needs a blackboard key, not a literal",
                    spec.name
                ),
                Some(format!("write `{}: \"{{{}}}\"`", spec.name, spec.name)),
            );
            return None;
        }
        match Value::from_literal(lit, spec.ty) {
            Ok(v) => match spec.constraints.check(&v) {
                Ok(()) => Some(PortBinding::Literal(v)),
                Err(m) => {
                    let doc = if spec.doc.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", spec.doc)
                    };
                    self.err(
                        def,
                        path,
                        Some(&spec.name),
                        format!("port `{}` ({}) {m}", spec.name, spec.ty),
                        Some(format!(
                            "`{}` takes {}{doc}",
                            spec.name,
                            spec.constraints.describe()
                        )),
                    );
                    None
                }
            },
            Err(e) => {
                let doc = if spec.doc.is_empty() {
                    String::new()
                } else {
                    format!("; `{}` is {}", spec.name, spec.doc)
                };
                self.err(
                    def,
                    path,
                    Some(&spec.name),
                    format!("port `{}` ({}): {e}", spec.name, spec.ty),
                    Some(format!("give {} or a {{key}}{doc}", spec.ty)),
                );
                None
            }
        }
    }

    pub(super) fn bind_guards(&mut self, id: NodeId, def: &NodeDef, scope: usize) {
        if def.guards.is_empty() {
            return;
        }
        let path = self.tree.info[id.index()].path.clone();
        let g = self.tree.guards.len();
        for (kind, text) in &def.guards {
            let field = kind.field();
            let mode = if kind.is_precondition() {
                Mode::Condition
            } else {
                Mode::Script
            };
            if let Some(prog) = self.program(def, &path, field, text, scope, mode) {
                self.deferred.push(Deferred::Script {
                    node: id,
                    field: field.to_string(),
                    scope,
                    prog,
                    site: ScriptSite::Guard(g, *kind),
                });
            }
        }
        self.tree.nodes[id.index()].guards = Some(g as u32);
        self.tree.guards.push(Guards {
            pre: def.guards.iter().any(|(k, _)| k.is_precondition()),
            ..Guards::default()
        });
    }

    pub(super) fn literal_port<'d>(&self, def: &'d NodeDef, port: &str) -> Option<&'d Literal> {
        def.ports.iter().find(|(k, _)| k == port).map(|(_, v)| v)
    }

    pub(super) fn check_deferred(&mut self) {
        // Scripts first, in tree order: their assignments type the entries they create,
        // which the literal and case conversions below then see.
        let (scripts, rest): (Vec<_>, Vec<_>) = std::mem::take(&mut self.deferred)
            .into_iter()
            .partition(|d| matches!(d, Deferred::Script { .. }));
        for d in scripts.into_iter().chain(rest) {
            match d {
                Deferred::Literal {
                    node,
                    binding,
                    slot,
                    raw,
                    field,
                } => {
                    let ty = self.tree.blackboard.entry_type(slot);
                    if ty == ValueType::Any {
                        continue;
                    }
                    match Value::from_literal(&raw, ty) {
                        Ok(v) => self.tree.bindings[binding] = PortBinding::Literal(v),
                        Err(e) => {
                            let key = self.tree.blackboard.entry_name(slot).to_string();
                            self.node_err(
                                node,
                                Some(&field),
                                format!("`{{{key}}}` holds {ty}: {e}"),
                                None,
                            );
                        }
                    }
                }
                Deferred::Cases { node, slot, raw } => {
                    let ty = self.tree.blackboard.entry_type(slot);
                    if ty == ValueType::Any {
                        continue;
                    }
                    let mut cases = Vec::new();
                    for (i, l) in raw.iter().enumerate() {
                        match Value::from_literal(l, ty) {
                            Ok(v) => cases.push(v),
                            Err(e) => {
                                self.node_err(
                                    node,
                                    Some("cases"),
                                    format!("case {i}: the variable holds {ty}: {e}"),
                                    None,
                                );
                            }
                        }
                    }
                    if let NodeState::Switch { cases: c, .. } =
                        &mut self.tree.nodes[node.index()].state
                    {
                        *c = Arc::from(cases);
                    }
                }
                Deferred::Script {
                    node,
                    field,
                    scope,
                    prog,
                    site,
                } => self.finish_script(node, &field, scope, prog, site),
            }
        }
    }
}
