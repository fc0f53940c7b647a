//! What BehaviorTree.CPP v4 has that this engine does not (yet), and what to use instead.
//! Sources: BT.CPP 4.10 `src/bt_factory.cpp` (the built-in IDs) and issue 11 (what is planned).

use bt_core::GuardKind;

/// The node IDs BT.CPP 4 registers itself (`BehaviorTreeFactory::BehaviorTreeFactory`). A
/// written file describes every other kind it uses in its `<TreeNodesModel>`.
pub const BUILTIN_IDS: &[&str] = &[
    "Fallback",
    "AsyncFallback",
    "Sequence",
    "AsyncSequence",
    "SequenceWithMemory",
    "Parallel",
    "ParallelAll",
    "ReactiveSequence",
    "ReactiveFallback",
    "IfThenElse",
    "WhileDoElse",
    "TryCatch",
    "Inverter",
    "RetryUntilSuccessful",
    "KeepRunningUntilFailure",
    "Repeat",
    "Timeout",
    "Delay",
    "RunOnce",
    "ForceSuccess",
    "ForceFailure",
    "AlwaysSuccess",
    "AlwaysFailure",
    "Script",
    "ScriptCondition",
    "SetBlackboard",
    "Sleep",
    "UnsetBlackboard",
    "SubTree",
    "Precondition",
    "Switch2",
    "Switch3",
    "Switch4",
    "Switch5",
    "Switch6",
    "LoopInt",
    "LoopBool",
    "LoopDouble",
    "LoopString",
    "WasEntryUpdated",
    "SkipUnlessUpdated",
    "WaitValueUpdate",
];

/// A BT.CPP node this engine does not have: why, and the nearest thing it does have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Missing {
    /// Why it is not here: a BT.CPP v3 name, or a node BT.CPP does not register either.
    pub status: &'static str,
    /// What to write instead, here.
    pub nearest: &'static str,
}

const V3: &str = "a BT.CPP v3 name, not in v4";

/// The BT.CPP node `id`, if this engine does not have it.
pub fn missing_node(id: &str) -> Option<Missing> {
    let (status, nearest) = match id {
        "ManualSelector" => (
            "not registered by BT.CPP either",
            "`Switch` on a blackboard entry",
        ),
        "SequenceStar" => (V3, "`SequenceWithMemory` (its v4 name)"),
        "ReactiveSequenceStar" | "FallbackStar" => (V3, "`Fallback` or `ReactiveFallback`"),
        "SubTreePlus" => (
            V3,
            "`<SubTree ID=\"...\" _autoremap=\"true\"/>` (v4 merged it into SubTree)",
        ),
        "RetryUntilSuccesful" => (V3, "`RetryUntilSuccessful` (v4 fixed the spelling)"),
        "BlackboardCheckInt"
        | "BlackboardCheckDouble"
        | "BlackboardCheckString"
        | "BlackboardCheckBool" => (
            V3,
            "`ScriptCondition` (`<ScriptCondition code=\"x == 3\"/>`)",
        ),
        _ => return None,
    };
    Some(Missing { status, nearest })
}

/// BT.CPP's pre- or post-condition attribute for each of our guards and hooks.
pub fn guard_attribute(g: GuardKind) -> &'static str {
    match g {
        GuardKind::FailureIf => "_failureIf",
        GuardKind::SuccessIf => "_successIf",
        GuardKind::SkipIf => "_skipIf",
        GuardKind::While => "_while",
        GuardKind::OnSuccess => "_onSuccess",
        GuardKind::OnFailure => "_onFailure",
        GuardKind::Post => "_post",
        GuardKind::OnHalted => "_onHalted",
    }
}

/// A port that BT.CPP reads as an entry's bare name (`output_key="done"`); here it is `{done}`.
pub fn is_bare_key_port(kind: &str, port: &str) -> bool {
    matches!(
        (kind, port),
        ("SetBlackboard", "output_key")
            | ("UnsetBlackboard", "key")
            | (
                "WasEntryUpdated" | "SkipUnlessUpdated" | "WaitValueUpdate",
                "entry"
            )
    )
}

/// A port whose value is a status: BT.CPP spells it in capitals (`convertFromString<NodeStatus>`).
pub fn is_status_port(kind: &str, port: &str) -> bool {
    matches!(
        (kind, port),
        ("Precondition", "else")
            | (
                "LoopInt" | "LoopBool" | "LoopDouble" | "LoopString",
                "if_empty"
            )
    )
}

/// The guard or hook a BT.CPP pre- or post-condition attribute maps to.
pub fn guard_of(attribute: &str) -> Option<GuardKind> {
    GuardKind::ALL
        .into_iter()
        .find(|g| guard_attribute(*g) == attribute)
}

/// A port type as BT.CPP files write it (C++ names, as `demangle` prints them, or ours).
pub fn port_type(text: &str) -> Option<bt_core::ValueType> {
    use bt_core::ValueType as T;
    let t = text.trim();
    if let Some(ours) = T::parse(t) {
        return Some(ours);
    }
    Some(match t {
        "" | "AnyTypeAllowed" | "BT::AnyTypeAllowed" => T::Any,
        "double" | "float" => T::FLOAT,
        "bool" => T::BOOL,
        "std::string" | "std::string_view" | "BT::StringView" => T::STRING,
        "int" | "long" | "long long" | "unsigned" | "unsigned int" | "unsigned long" | "short"
        | "unsigned short" | "int8_t" | "int16_t" | "int32_t" | "int64_t" | "uint8_t"
        | "uint16_t" | "uint32_t" | "uint64_t" | "size_t" | "std::size_t" => T::INT,
        s if s.starts_with("std::__cxx11::basic_string<char") => T::STRING,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_missing_node_is_a_btcpp_name_we_do_not_register() {
        let ours = bt_core::Registry::with_builtins();
        for id in BUILTIN_IDS {
            // SwitchN is read as our Switch (`read.rs`), not registered under its own name.
            if id.starts_with("Switch") {
                assert!(missing_node(id).is_none(), "`{id}` is read as Switch");
                continue;
            }
            match (ours.get(id), missing_node(id)) {
                (Some(_), None) | (None, Some(_)) => {}
                (Some(_), Some(_)) => panic!("`{id}` is ours and listed as missing"),
                (None, None) => panic!("BT.CPP's `{id}` is neither ours nor listed as missing"),
            }
        }
    }

    #[test]
    fn guards_map_both_ways() {
        for g in GuardKind::ALL {
            assert_eq!(guard_of(guard_attribute(g)), Some(g));
        }
        assert_eq!(guard_of("_onSuccess"), Some(GuardKind::OnSuccess));
        assert_eq!(guard_of("_onsuccess"), None);
    }

    #[test]
    fn cpp_type_names_map_to_ours() {
        use bt_core::ValueType as T;
        assert_eq!(port_type("double"), Some(T::FLOAT));
        assert_eq!(port_type("std::string"), Some(T::STRING));
        assert_eq!(port_type("unsigned int"), Some(T::INT));
        assert_eq!(
            port_type("list<float>"),
            Some(T::List(bt_core::ScalarType::Float))
        );
        assert_eq!(port_type("geometry_msgs::msg::Pose"), None);
    }
}
