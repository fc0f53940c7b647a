//! Instantiating a SubTree: its scope, remapping and autoremap, and cycle and size limits.

use super::*;

impl Builder<'_> {
    pub(super) fn instantiate_subtree(
        &mut self,
        id: NodeId,
        def: &NodeDef,
        scope: usize,
        path: &str,
        depth: u32,
    ) -> Option<NodeId> {
        let name = match self.literal_port(def, "tree") {
            Some(Literal::Str(s)) if parse_key_ref(s).is_none() => s.clone(),
            Some(_) => {
                self.err(
                    def,
                    path,
                    Some("tree"),
                    "`tree` must name a tree literally".into(),
                    None,
                );
                return None;
            }
            None => return None, // reported as a missing port
        };
        let lib = self.lib;
        let Some(tdef) = lib.get(&name) else {
            let help = did_you_mean(&name, lib.trees.iter().map(|t| t.name.as_str()))
                .map(|s| format!("did you mean `{s}`?"))
                .unwrap_or_else(|| format!("trees: {}", tree_names(lib)));
            self.err(
                def,
                path,
                Some("tree"),
                format!("there is no tree named `{name}`"),
                Some(help),
            );
            return None;
        };
        if let Some(pos) = self.stack.iter().position(|t| *t == name) {
            let mut cycle: Vec<&str> = self.stack[pos..].iter().map(String::as_str).collect();
            cycle.push(&name);
            self.err(
                def,
                path,
                Some("tree"),
                format!("subtree cycle: {}", cycle.join(" -> ")),
                Some("a tree cannot contain itself".into()),
            );
            return None;
        }
        let autoremap = matches!(
            self.literal_port(def, "autoremap"),
            Some(Literal::Bool(true))
        );
        let child_scope = self.scopes.len();
        self.scopes.push(Scope {
            map: HashMap::new(),
            parent: Some(scope),
            autoremap,
            prefix: path.to_string(),
        });
        let declared = tdef.ports.as_deref();
        let mut shown = Vec::new();
        for (port, lit) in &def.ports {
            if port == "tree" || port == "autoremap" {
                continue;
            }
            shown.push((port.clone(), literal_text(lit)));
            let spec = match declared {
                Some(ports) => match ports.iter().find(|p| &p.name == port) {
                    Some(s) => Some(s.clone()),
                    None => {
                        let names: Vec<&str> = ports.iter().map(|p| p.name.as_str()).collect();
                        let help =
                            did_you_mean(port, names.iter().copied().chain(["tree", "autoremap"]))
                                .map(|s| format!("did you mean `{s}`?"))
                                .unwrap_or_else(|| {
                                    format!("tree `{name}` declares ports: {}", names.join(", "))
                                });
                        self.err_key(
                            def,
                            path,
                            port,
                            format!("tree `{name}` has no port `{port}`"),
                            help,
                        );
                        continue;
                    }
                },
                None => None,
            };
            let ty = spec.as_ref().map_or(ValueType::Any, |s| s.ty);
            if let Literal::Str(s) = lit
                && let Some(key) = parse_key_ref(s)
            {
                let key = if key == "=" { port.as_str() } else { key };
                if !is_valid_key(key) {
                    self.err(
                        def,
                        path,
                        Some(port),
                        format!("`{key}` is not a valid blackboard key"),
                        None,
                    );
                    continue;
                }
                let slot = self.lookup(scope, key);
                if let Err(m) = self.unify(slot, ty, format!("port `{port}` of subtree `{path}`")) {
                    self.err(def, path, Some(port), m, None);
                }
                self.scopes[child_scope].map.insert(port.clone(), slot);
            } else {
                match Value::from_literal(lit, ty) {
                    Ok(v) => {
                        // The entry's type is recorded like a port's, so a use inside the
                        // subtree that disagrees is a load error, not a tick-time one.
                        let slot = self.new_slot(child_scope, port, ValueType::Any);
                        let t = if ty == ValueType::Any {
                            v.value_type()
                        } else {
                            ty
                        };
                        let _ = self.unify(
                            slot,
                            t,
                            format!(
                                "the value `{port}: {}` given to subtree `{path}`",
                                literal_text(lit)
                            ),
                        );
                        self.tree.blackboard.set_initial(slot, v);
                    }
                    Err(e) => self.err(
                        def,
                        path,
                        Some(port),
                        format!("port `{port}` ({ty}): {e}"),
                        None,
                    ),
                }
            }
        }
        for spec in declared.unwrap_or(&[]) {
            if def.ports.iter().any(|(k, _)| *k == spec.name) {
                continue;
            }
            match &spec.default {
                PortDefault::Literal(l) => match Value::from_literal(l, spec.ty) {
                    Ok(v) => {
                        let slot = self.new_slot(child_scope, &spec.name, ValueType::Any);
                        let _ = self.unify(
                            slot,
                            spec.ty,
                            format!("the declaration of port `{}` of tree `{name}`", spec.name),
                        );
                        self.tree.blackboard.set_initial(slot, v);
                    }
                    Err(e) => self.err(
                        def,
                        path,
                        Some(&spec.name),
                        format!("the default of port `{}` of tree `{name}`: {e}", spec.name),
                        None,
                    ),
                },
                PortDefault::Key(k) => {
                    let slot = self.lookup(scope, k);
                    let who = format!(
                        "the default `{{{k}}}` of port `{}` of tree `{name}`",
                        spec.name
                    );
                    if let Err(m) = self.unify(slot, spec.ty, who) {
                        self.err(def, path, None, m, None);
                    }
                    self.scopes[child_scope].map.insert(spec.name.clone(), slot);
                }
                PortDefault::Optional => {}
                PortDefault::Required if autoremap => {}
                PortDefault::Required => {
                    let doc = if spec.doc.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", spec.doc)
                    };
                    self.err(
                        def,
                        path,
                        None,
                        format!(
                            "tree `{name}` needs port `{}` ({}){doc}",
                            spec.name, spec.ty
                        ),
                        Some(format!(
                            "add `{}: <value or {{key}}>` to this SubTree",
                            spec.name
                        )),
                    );
                }
            }
        }
        self.tree.info[id.index()].ports.extend(shown);
        self.stack.push(name);
        let child_path = format!("{path}/{}", segment(&tdef.root));
        let child = self.build_node(&tdef.root, child_scope, child_path, Some(id), depth + 1);
        self.stack.pop();
        child
    }
}
