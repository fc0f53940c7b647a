//! The test host: primitives tested in-process, through their rlib, against `driver-mock`.
//!
//! ```ignore
//! let mock = MockCell::new();
//! mock.tracker().set_body("pin", pin_pose);
//! let mut host = TestHost::new(mock.clone()).with_plugin(primitive_approach::bt_plugin_table(), "approach");
//! let (outcome, events) = host.run_node(NodeDef::new("Approach").port("object", Literal::Str("pin".into())));
//! assert_eq!(outcome.status, Status::Success);
//! ```

use crate::backends::mock::cell_from_mock;
use bt_core::{BuildError, NodeDef, Recorder, Registry, Tree, TreeDef, TreeLibrary};
use bt_host::{PluginSet, RunConfig, RunOutcome, SharedCell, lock_cell, run};
use bt_plugin_api::abi::BtPluginTable;
use driver_api::World;
use driver_mock::MockCell;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A host over a [`MockCell`], with in-process plugins registered.
pub struct TestHost {
    pub mock: MockCell,
    pub cell: SharedCell,
    pub registry: Registry,
    pub config: RunConfig,
    plugins: PluginSet,
}

impl std::fmt::Debug for TestHost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TestHost")
            .field("plugins", &self.plugins)
            .finish()
    }
}

impl TestHost {
    /// A host with the builtin node kinds and the mock cell (roles `left`, `right`). Runs stop
    /// after 60 s of simulated time.
    pub fn new(mock: MockCell) -> Self {
        let cell = Arc::new(Mutex::new(cell_from_mock(&mock)));
        Self {
            mock,
            cell,
            registry: Registry::with_builtins(),
            config: RunConfig {
                max_time: Some(Duration::from_secs(60)),
                ..RunConfig::default()
            },
            plugins: PluginSet::default(),
        }
    }

    /// Registers an in-process plugin table (`my_primitive::bt_plugin_table()`).
    pub fn with_plugin(mut self, table: &'static BtPluginTable, name: &str) -> Self {
        let mut one = PluginSet::default();
        one.add_static(table, name).expect("a valid plugin table");
        one.register_into(&mut self.registry, Some(self.cell.clone()))
            .expect("registering the plugin");
        self.plugins
            .add_static(table, name)
            .expect("a valid plugin table");
        self
    }

    /// Registers already loaded plugins (e.g. loaded with dlopen).
    pub fn with_plugin_set(mut self, set: PluginSet) -> Self {
        set.register_into(&mut self.registry, Some(self.cell.clone()))
            .expect("registering the plugins");
        self.plugins = set;
        self
    }

    /// Builds a one-tree library with `root` as the main tree.
    pub fn build(&self, root: NodeDef) -> Result<Tree, Vec<BuildError>> {
        let lib = TreeLibrary {
            trees: vec![TreeDef {
                name: "main".into(),
                ports: None,
                root,
                source: Default::default(),
            }],
            main: "main".into(),
            enums: Vec::new(),
        };
        bt_core::build(&self.registry, &lib).map(|o| o.tree)
    }

    /// Runs a built tree with the host's [`RunConfig`]; returns the outcome and the events.
    pub fn run(&mut self, tree: &mut Tree) -> (RunOutcome, Recorder) {
        let mut rec = Recorder::default();
        let mut world = self.mock.clone();
        let out = run(tree, &self.cell, &mut world, &self.config, &mut rec);
        (out, rec)
    }

    /// Builds and runs `root`. Panics on a build error (tests want to see it).
    pub fn run_node(&mut self, root: NodeDef) -> (RunOutcome, Recorder) {
        let mut tree = self
            .build(root)
            .unwrap_or_else(|e| panic!("build failed: {e:?}"));
        self.run(&mut tree)
    }

    /// Advances the mock world by `dt`, stepping the cell every control period.
    pub fn advance(&mut self, dt: Duration) {
        let period = self.config.control_period;
        let mut left = dt;
        while left > Duration::ZERO {
            let step = left.min(period);
            World::advance(&mut self.mock, step);
            let now = self.mock.now();
            lock_cell(&self.cell).step(now);
            left -= step;
        }
    }

    /// Ticks the tree once at the mock's current time.
    pub fn tick(&mut self, tree: &mut Tree, sink: &mut Recorder) -> bt_core::Status {
        tree.tick(self.mock.now(), sink)
    }

    /// Every error message in the events.
    pub fn errors(events: &Recorder) -> Vec<String> {
        events
            .events
            .iter()
            .filter_map(|e| match &e.kind {
                bt_core::RecordedKind::Log {
                    level: bt_core::Level::Error,
                    message,
                } => Some(message.clone()),
                _ => None,
            })
            .collect()
    }
}

/// The path of a primitive's built cdylib, for dlopen tests.
///
/// A primitive crate has `crate-type = ["cdylib", "rlib"]`, so the compilation that builds its
/// rlib for the test also writes the cdylib into the target's `deps/` (and, for a top-level
/// build, its parent). The test executable lives in `deps/`, which respects `CARGO_TARGET_DIR`.
pub fn built_cdylib(crate_name: &str) -> std::path::PathBuf {
    let name = format!(
        "{}{}.{}",
        std::env::consts::DLL_PREFIX,
        crate_name.replace('-', "_"),
        std::env::consts::DLL_EXTENSION
    );
    let exe = std::env::current_exe().expect("the test executable has a path");
    let deps = exe.parent().expect("the test executable is in a directory");
    for dir in [deps.parent().unwrap_or(deps), deps] {
        let p = dir.join(&name);
        if p.is_file() {
            return p;
        }
    }
    panic!("{name} not found next to {}", deps.display());
}
