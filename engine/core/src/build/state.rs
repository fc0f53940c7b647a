//! Each built-in kind's run-time state from its definition (thresholds, cases, scripts), with
//! the checks only a literal allows at load.

use super::*;

impl Builder<'_> {
    pub(super) fn builtin_state(
        &mut self,
        id: NodeId,
        b: Builtin,
        def: &NodeDef,
        scope: usize,
    ) -> NodeState {
        let path = self.tree.info[id.index()].path.clone();
        let first = self.tree.nodes[id.index()].first_port as usize;
        let binding = |s: &Self, i: usize| s.tree.bindings.get(first + i).cloned();
        let n = def.children.len() as i64;
        let mut state = NodeState::initial(b);
        match b {
            Builtin::Parallel | Builtin::ParallelAll => {
                let ports: &[&str] = if b == Builtin::Parallel {
                    &["success_count", "failure_count"]
                } else {
                    &["max_failures"]
                };
                for (i, p) in ports.iter().enumerate() {
                    if let Some(PortBinding::Literal(Value::Int(t))) = binding(self, i)
                        && (t > n || t < -(n + 1))
                    {
                        self.err(
                            def,
                            &path,
                            Some(p),
                            format!("`{p}: {t}` cannot be reached with {n} children"),
                            Some(format!("use a value from {} to {n}", -(n + 1))),
                        );
                    }
                }
            }
            Builtin::Scripted => {
                if let Some(PortBinding::Literal(Value::List(items))) = binding(self, 0) {
                    let mut statuses = Vec::new();
                    for it in items.iter() {
                        let text = it.as_str().unwrap_or("");
                        // `running*300` repeats a status, so long runs stay readable.
                        let (s, times) = match text.split_once('*') {
                            Some((s, n)) => match n.trim().parse::<usize>() {
                                Ok(n)
                                    if (1..=MAX_SCRIPT_REPEAT).contains(&n)
                                        && statuses.len() + n <= MAX_SCRIPT_REPEAT =>
                                {
                                    (s.trim(), n)
                                }
                                _ => {
                                    self.err(def, &path, Some("statuses"), format!("`{text}`: the repeat count must be a number from 1 to {MAX_SCRIPT_REPEAT}"), None);
                                    continue;
                                }
                            },
                            None => (text, 1),
                        };
                        match Status::parse(s) {
                            Some(st) if st != Status::Idle => {
                                statuses.extend(std::iter::repeat_n(st, times))
                            }
                            _ => {
                                let help =
                                    did_you_mean(s, ["running", "success", "failure", "skipped"])
                                        .map(|d| format!("did you mean `{d}`?"))
                                        .unwrap_or_else(|| {
                                            "use running, success, failure or skipped".into()
                                        });
                                self.err(
                                    def,
                                    &path,
                                    Some("statuses"),
                                    format!("`{s}` is not a status a leaf can return"),
                                    Some(help),
                                );
                            }
                        }
                    }
                    if statuses.len() > MAX_SCRIPT_REPEAT {
                        self.err(
                            def,
                            &path,
                            Some("statuses"),
                            format!(
                                "the script has {} statuses; the limit is {MAX_SCRIPT_REPEAT}",
                                statuses.len()
                            ),
                            None,
                        );
                        statuses.clear();
                    }
                    if statuses.is_empty() && items.is_empty() {
                        self.err(
                            def,
                            &path,
                            Some("statuses"),
                            "the status list is empty".into(),
                            Some("give at least one status".into()),
                        );
                    }
                    if !statuses.is_empty() {
                        state = NodeState::Scripted {
                            statuses: Arc::from(statuses),
                            next: 0,
                        };
                    }
                } else if let Some(PortBinding::Entry(_)) = binding(self, 0) {
                    self.err(
                        def,
                        &path,
                        Some("statuses"),
                        "the status list must be written in the file".into(),
                        None,
                    );
                }
            }
            Builtin::Check | Builtin::ScriptCondition | Builtin::Script | Builtin::Precondition => {
                if b == Builtin::Precondition
                    && let Some(PortBinding::Literal(Value::String(e))) = binding(self, 1)
                    && crate::tree::parse_else(&e).is_none()
                {
                    self.err(
                        def,
                        &path,
                        Some("else"),
                        format!("`else: {e}` is not a status"),
                        Some("use success, failure, skipped or running".into()),
                    );
                }
                let (field, mode, site) = match b {
                    Builtin::Check => ("expr", Mode::Condition, ScriptSite::Condition),
                    Builtin::ScriptCondition => ("code", Mode::Condition, ScriptSite::Condition),
                    Builtin::Precondition => ("if", Mode::Condition, ScriptSite::Precondition),
                    _ => ("code", Mode::Script, ScriptSite::Script),
                };
                match binding(self, 0) {
                    Some(PortBinding::Literal(Value::String(text))) => {
                        if let Some(prog) = self.program(def, &path, field, &text, scope, mode) {
                            self.deferred.push(Deferred::Script {
                                node: id,
                                field: field.into(),
                                scope,
                                prog,
                                site,
                            });
                        }
                    }
                    Some(PortBinding::Entry(_)) => {
                        self.err(
                            def,
                            &path,
                            Some(field),
                            "the script must be written in the file, not read from a key".into(),
                            None,
                        );
                    }
                    _ => {}
                }
            }
            Builtin::LoopInt | Builtin::LoopBool | Builtin::LoopDouble | Builtin::LoopString => {
                if let Some(PortBinding::Literal(Value::String(e))) = binding(self, 2)
                    && !crate::tree::parse_else(&e).is_some_and(|s| s != Status::Running)
                {
                    self.err(
                        def,
                        &path,
                        Some("if_empty"),
                        format!("`if_empty: {e}` is not success, failure or skipped"),
                        None,
                    );
                }
            }
            Builtin::UnsetBlackboard
            | Builtin::WasEntryUpdated
            | Builtin::SkipUnlessUpdated
            | Builtin::WaitValueUpdate => {
                let port = if b == Builtin::UnsetBlackboard {
                    "key"
                } else {
                    "entry"
                };
                if !matches!(binding(self, 0), Some(PortBinding::Entry(_)) | None) {
                    self.err(
                        def,
                        &path,
                        Some(port),
                        format!("`{port}` names a blackboard entry, not a value"),
                        Some(format!("write `{port}: \"{{key}}\"`")),
                    );
                }
            }
            Builtin::Switch => {
                let raw = self.literal_port(def, "cases").cloned();
                match raw {
                    Some(Literal::List(items)) => {
                        if def.children.len() != items.len() + 1 {
                            self.err(
                                def,
                                &path,
                                Some("children"),
                                format!(
                                    "`Switch` with {} cases takes {} children (one per case, then the default), but has {}",
                                    items.len(),
                                    items.len() + 1,
                                    def.children.len()
                                ),
                                None,
                            );
                        }
                        let cases: Vec<Value> = items
                            .iter()
                            .filter_map(|l| Value::from_literal(l, ValueType::Any).ok())
                            .collect();
                        if let Some(PortBinding::Entry(slot)) = binding(self, 0) {
                            self.deferred.push(Deferred::Cases {
                                node: id,
                                slot,
                                raw: items.clone(),
                            });
                        }
                        state = NodeState::Switch {
                            cases: Arc::from(cases),
                            running: None,
                        };
                    }
                    Some(other) => self.err(
                        def,
                        &path,
                        Some("cases"),
                        format!("`cases` must be a list, found {}", other.describe()),
                        None,
                    ),
                    None => {}
                }
            }
            Builtin::SetBlackboard => {
                let out = binding(self, 0);
                let val = binding(self, 1);
                if let (Some(PortBinding::Entry(slot)), Some(PortBinding::Literal(_))) = (out, val)
                    && let Some(raw) = self.literal_port(def, "value").cloned()
                {
                    self.deferred.push(Deferred::Literal {
                        node: id,
                        binding: first + 1,
                        slot,
                        raw,
                        field: "value".into(),
                    });
                }
            }
            _ => {}
        }
        state
    }
}
