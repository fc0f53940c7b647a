//! Arm models from URDF: a serial chain of six revolute joints, with the collision elements of
//! every link. URDF files are untrusted input: every problem is a [`UrdfError`] with the line
//! and column it is at, never a panic.
//!
//! Read with roxmltree (positions kept, no DTD), not urdf-rs: urdf-rs defaults a missing
//! `<limit>` to zeros, reports no positions and pulls in four XML parsers.

use std::collections::HashMap;

use nalgebra::Isometry3;
use roxmltree::{Document, Node};

use crate::{ArmModel, DOF, JointLimits, JointSpec, ModelError, Origin, Pose};

/// The VS060 as a URDF file (`drivers/kinematics/urdf/vs060.urdf`), the same data as
/// [`ArmModel::vs060`] (drift-tested).
pub const VS060_URDF: &str = include_str!("../urdf/vs060.urdf");

/// Files larger than this are refused before parsing (a URDF of a 6-axis arm is a few kB).
const MAX_URDF_BYTES: usize = 4 << 20;

/// A 1-based line and column in the URDF text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UrdfLocation {
    /// Line, from 1.
    pub line: u32,
    /// Column (in characters), from 1.
    pub column: u32,
}

impl std::fmt::Display for UrdfLocation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// What is wrong with a URDF file, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {kind}")]
pub struct UrdfError {
    /// Where in the text.
    pub location: UrdfLocation,
    /// What.
    pub kind: UrdfErrorKind,
}

/// The kinds of [`UrdfError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfErrorKind {
    /// Not well-formed XML (or a DTD, which is refused).
    #[error("not valid XML: {0}")]
    Xml(String),
    /// Larger than the size limit.
    #[error("file of {bytes} bytes is larger than the {limit} bytes a URDF may have")]
    TooLarge {
        /// Size of the text.
        bytes: usize,
        /// The limit.
        limit: usize,
    },
    /// The root element is not `<robot>`.
    #[error("the root element is <{0}>, not <robot>")]
    NotARobot(String),
    /// A required element is absent.
    #[error("<{parent}> has no <{child}>")]
    MissingElement {
        /// The element that should contain it.
        parent: String,
        /// The missing element.
        child: &'static str,
    },
    /// A required attribute is absent.
    #[error(
        "<{element}> has no `{attribute}` attribute{}",
        hint(element, attribute)
    )]
    MissingAttribute {
        /// Element name.
        element: String,
        /// Attribute name.
        attribute: &'static str,
    },
    /// An attribute is not the number or numbers it should be.
    #[error("`{attribute}` of <{element}> must be {expected}, got {value:?}")]
    BadNumber {
        /// Element name.
        element: String,
        /// Attribute name.
        attribute: &'static str,
        /// What it should be.
        expected: &'static str,
        /// What it is.
        value: String,
    },
    /// Two links or two joints have the same name.
    #[error("{what} `{name}` is defined twice")]
    Duplicate {
        /// "link" or "joint".
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint `{joint}` names {role} link `{link}`, which is not defined")]
    UnknownLink {
        /// Joint name.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The link name.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link `{link}` is the child of two joints (`{first}` and `{second}`)")]
    TwoParents {
        /// Link name.
        link: String,
        /// The first joint.
        first: String,
        /// The second joint.
        second: String,
    },
    /// No link, or more than one, lacks a parent.
    #[error("the links must form one tree with one root, found {0} roots")]
    Roots(usize),
    /// Some links are not reachable from the root (a loop of joints).
    #[error("link `{0}` is not connected to the root (a loop of joints?)")]
    Disconnected(String),
    /// A link has more than one child joint.
    #[error("not a serial chain: link `{link}` has child joints `{first}` and `{second}`")]
    NotSerial {
        /// The branching link.
        link: String,
        /// One child joint.
        first: String,
        /// Another.
        second: String,
    },
    /// A joint type the model cannot represent.
    #[error("joint `{joint}` is of type `{kind}`: {why}")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its type.
        kind: String,
        /// Why it is refused.
        why: &'static str,
    },
    /// Not six revolute joints along the chain.
    #[error("the chain from `{root}` has {found} revolute joints; an arm model needs {DOF}")]
    JointCount {
        /// The root link.
        root: String,
        /// How many.
        found: usize,
    },
    /// A geometry element that is not one of box, cylinder, capsule, sphere, mesh.
    #[error("<geometry> must hold one of <box>, <cylinder>, <capsule>, <sphere>, <mesh>")]
    BadGeometry,
    /// A size that must be positive is not.
    #[error("`{attribute}` of <{element}> must be positive, got {value}")]
    NotPositive {
        /// Element name.
        element: String,
        /// Attribute name.
        attribute: &'static str,
        /// The value.
        value: f64,
    },
    /// The joint data is invalid as a model (zero axis, lower > upper, ...).
    #[error("{0}")]
    Model(ModelError),
}

fn hint(element: &str, attribute: &str) -> &'static str {
    match (element, attribute) {
        ("limit", "acceleration") => {
            " (an extension: URDF has no acceleration limit; give MoveIt's max_acceleration in rad/s²)"
        }
        ("limit", "lower" | "upper") => {
            " (URDF would default it to 0; an arm model needs the real position limits)"
        }
        _ => "",
    }
}

/// A collision element's shape, in its origin frame (cylinders and capsules along z).
#[derive(Clone, Debug, PartialEq)]
pub enum UrdfGeometry {
    /// `<box size="x y z"/>`, full side lengths.
    Box {
        /// Side lengths (m).
        size: [f64; 3],
    },
    /// `<cylinder radius length/>`.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length along z (m).
        length: f64,
    },
    /// `<capsule radius length/>` (an extension, as Drake and urdf-rs read it): a cylinder of
    /// `length` with hemispherical caps, so `length + 2·radius` long overall.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylindrical part (m).
        length: f64,
    },
    /// `<sphere radius/>`.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// `<mesh filename scale/>`: kept, not loaded.
    Mesh {
        /// The file as written.
        filename: String,
        /// Scale per axis (1 if absent).
        scale: [f64; 3],
    },
}

/// One `<collision>` element.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfCollision {
    /// The shape's frame in its link's frame (after folding fixed joints, see [`UrdfLink`]).
    pub origin: Pose,
    /// The shape.
    pub geometry: UrdfGeometry,
    /// Where the `<collision>` element is.
    pub location: UrdfLocation,
}

/// A moving body of the arm: a link of the chain and every link fixed to it.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfLink {
    /// The name of the chain's link (the base link, or a revolute joint's child).
    pub name: String,
    /// Collision elements of this link and of the links fixed to it, in this link's frame.
    pub collisions: Vec<UrdfCollision>,
}

/// A 6-axis arm read from URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfArm {
    /// `<robot name>`.
    pub name: String,
    /// The six revolute joints, base to flange; fixed joints between them are folded into the
    /// next joint's origin.
    pub joints: [JointSpec; DOF],
    /// `links[0]` is the root link (the base frame); `links[i + 1]` is joint `i`'s child.
    pub links: [UrdfLink; DOF + 1],
}

impl UrdfArm {
    /// Reads a URDF text. Errors are located in `text`.
    pub fn parse(text: &str) -> Result<Self, UrdfError> {
        if text.len() > MAX_URDF_BYTES {
            return Err(UrdfError {
                location: UrdfLocation { line: 1, column: 1 },
                kind: UrdfErrorKind::TooLarge {
                    bytes: text.len(),
                    limit: MAX_URDF_BYTES,
                },
            });
        }
        let doc = Document::parse(text).map_err(|e| UrdfError {
            location: UrdfLocation {
                line: e.pos().row,
                column: e.pos().col,
            },
            kind: UrdfErrorKind::Xml(e.to_string()),
        })?;
        Reader { doc: &doc }.arm()
    }

    /// The kinematic model (no tool; add one with [`ArmModel::with_tool`]).
    pub fn model(&self) -> ArmModel {
        ArmModel::from_joints(self.joints.clone(), Pose::identity())
            .expect("the joints were checked when the URDF was read")
    }
}

impl ArmModel {
    /// A model from a URDF text: see [`UrdfArm::parse`].
    pub fn from_urdf(text: &str) -> Result<Self, UrdfError> {
        Ok(UrdfArm::parse(text)?.model())
    }
}

struct Reader<'a, 'input> {
    doc: &'a Document<'input>,
}

struct JointNode<'a, 'input> {
    node: Node<'a, 'input>,
    name: String,
    parent: String,
    child: String,
}

impl<'a, 'input> Reader<'a, 'input> {
    fn at(&self, node: Node, kind: UrdfErrorKind) -> UrdfError {
        let p = self.doc.text_pos_at(node.range().start);
        UrdfError {
            location: UrdfLocation {
                line: p.row,
                column: p.col,
            },
            kind,
        }
    }

    fn at_attribute(&self, node: Node, attribute: &str, kind: UrdfErrorKind) -> UrdfError {
        match node.attribute_node(attribute) {
            Some(a) => {
                let p = self.doc.text_pos_at(a.range_value().start);
                UrdfError {
                    location: UrdfLocation {
                        line: p.row,
                        column: p.col,
                    },
                    kind,
                }
            }
            None => self.at(node, kind),
        }
    }

    fn attribute(&self, node: Node<'a, 'input>, name: &'static str) -> Result<&'a str, UrdfError> {
        node.attribute(name).ok_or_else(|| {
            self.at(
                node,
                UrdfErrorKind::MissingAttribute {
                    element: node.tag_name().name().into(),
                    attribute: name,
                },
            )
        })
    }

    fn child(
        &self,
        node: Node<'a, 'input>,
        name: &'static str,
    ) -> Result<Node<'a, 'input>, UrdfError> {
        self.optional_child(node, name).ok_or_else(|| {
            self.at(
                node,
                UrdfErrorKind::MissingElement {
                    parent: node.tag_name().name().into(),
                    child: name,
                },
            )
        })
    }

    fn optional_child(&self, node: Node<'a, 'input>, name: &str) -> Option<Node<'a, 'input>> {
        node.children()
            .find(|c| c.is_element() && c.tag_name().name() == name)
    }

    fn numbers<const N: usize>(
        &self,
        node: Node,
        attribute: &'static str,
        text: &str,
    ) -> Result<[f64; N], UrdfError> {
        let bad = || {
            self.at_attribute(
                node,
                attribute,
                UrdfErrorKind::BadNumber {
                    element: node.tag_name().name().into(),
                    attribute,
                    expected: match N {
                        1 => "a finite number",
                        _ => "three finite numbers separated by spaces",
                    },
                    value: text.into(),
                },
            )
        };
        let mut out = [0.0; N];
        let mut words = text.split_ascii_whitespace();
        for slot in &mut out {
            let v: f64 = words.next().ok_or_else(bad)?.parse().map_err(|_| bad())?;
            if !v.is_finite() {
                return Err(bad());
            }
            *slot = v;
        }
        if words.next().is_some() {
            return Err(bad());
        }
        Ok(out)
    }

    fn number(&self, node: Node<'a, 'input>, attribute: &'static str) -> Result<f64, UrdfError> {
        let text = self.attribute(node, attribute)?;
        Ok(self.numbers::<1>(node, attribute, text)?[0])
    }

    fn positive(&self, node: Node<'a, 'input>, attribute: &'static str) -> Result<f64, UrdfError> {
        let v = self.number(node, attribute)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.at_attribute(
                node,
                attribute,
                UrdfErrorKind::NotPositive {
                    element: node.tag_name().name().into(),
                    attribute,
                    value: v,
                },
            ))
        }
    }

    /// `<origin xyz rpy>` of `node`, identity when absent; each attribute defaults to zeros.
    fn origin(&self, node: Node<'a, 'input>) -> Result<Origin, UrdfError> {
        let Some(o) = self.optional_child(node, "origin") else {
            return Ok(Origin::default());
        };
        let triple = |name: &'static str| match o.attribute(name) {
            Some(text) => self.numbers::<3>(o, name, text),
            None => Ok([0.0; 3]),
        };
        Ok(Origin {
            xyz: triple("xyz")?,
            rpy: triple("rpy")?,
        })
    }

    fn arm(&self) -> Result<UrdfArm, UrdfError> {
        let robot = self.doc.root_element();
        if robot.tag_name().name() != "robot" {
            return Err(self.at(
                robot,
                UrdfErrorKind::NotARobot(robot.tag_name().name().into()),
            ));
        }
        let name = robot.attribute("name").unwrap_or_default().to_string();

        let mut links: HashMap<&str, Node> = HashMap::new();
        let mut link_order = Vec::new();
        for l in robot.children().filter(|c| c.has_tag_name("link")) {
            let n = self.attribute(l, "name")?;
            if links.insert(n, l).is_some() {
                return Err(self.at(l, duplicate("link", n)));
            }
            link_order.push(n);
        }
        let mut joints: Vec<JointNode> = Vec::new();
        let mut joint_names: HashMap<&str, ()> = HashMap::new();
        for j in robot.children().filter(|c| c.has_tag_name("joint")) {
            let n = self.attribute(j, "name")?;
            if joint_names.insert(n, ()).is_some() {
                return Err(self.at(j, duplicate("joint", n)));
            }
            let link_of = |role: &'static str| -> Result<String, UrdfError> {
                let e = self.child(j, role)?;
                let link = self.attribute(e, "link")?;
                if !links.contains_key(link) {
                    return Err(self.at_attribute(
                        e,
                        "link",
                        UrdfErrorKind::UnknownLink {
                            joint: n.into(),
                            role,
                            link: link.into(),
                        },
                    ));
                }
                Ok(link.into())
            };
            joints.push(JointNode {
                node: j,
                name: n.into(),
                parent: link_of("parent")?,
                child: link_of("child")?,
            });
        }

        // One parent per link, one root, and (serial) one child joint per link.
        let mut parent_of: HashMap<&str, usize> = HashMap::new();
        let mut children_of: HashMap<&str, usize> = HashMap::new();
        for (k, j) in joints.iter().enumerate() {
            if let Some(&first) = parent_of.get(j.child.as_str()) {
                return Err(self.at(
                    j.node,
                    UrdfErrorKind::TwoParents {
                        link: j.child.clone(),
                        first: joints[first].name.clone(),
                        second: j.name.clone(),
                    },
                ));
            }
            parent_of.insert(&j.child, k);
            if let Some(&first) = children_of.get(j.parent.as_str()) {
                return Err(self.at(
                    j.node,
                    UrdfErrorKind::NotSerial {
                        link: j.parent.clone(),
                        first: joints[first].name.clone(),
                        second: j.name.clone(),
                    },
                ));
            }
            children_of.insert(&j.parent, k);
        }
        let roots: Vec<&str> = link_order
            .iter()
            .copied()
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        if roots.len() != 1 {
            let at = roots.get(1).map_or(robot, |l| links[l]);
            return Err(self.at(at, UrdfErrorKind::Roots(roots.len())));
        }
        let root = roots[0];

        // Walk the chain from the root, folding fixed joints.
        let mut chain_joints: Vec<JointSpec> = Vec::with_capacity(DOF);
        let mut bodies: Vec<UrdfLink> = vec![UrdfLink {
            name: root.into(),
            collisions: self.collisions(links[root], &Isometry3::identity())?,
        }];
        let mut visited = 1;
        // The current link's frame in the last moving body's frame.
        let mut fixed = Isometry3::identity();
        let mut link = root;
        while let Some(&k) = children_of.get(link) {
            let j = &joints[k];
            visited += 1;
            if visited > link_order.len() {
                // Only reachable through a loop, which one parent per link rules out; kept so
                // that a mistake there cannot spin for ever.
                return Err(self.at(j.node, UrdfErrorKind::Disconnected(j.child.clone())));
            }
            let kind = self.attribute(j.node, "type")?;
            let origin = self.origin(j.node)?;
            let placed = fixed * origin.to_isometry();
            match kind {
                "fixed" => {
                    fixed = placed;
                    let body = bodies.last_mut().expect("the root is a body");
                    body.collisions
                        .extend(self.collisions(links[j.child.as_str()], &fixed)?);
                }
                "revolute" => {
                    if self.optional_child(j.node, "mimic").is_some() {
                        return Err(self.at(
                            j.node,
                            unsupported(j, kind, "mimic joints are not supported"),
                        ));
                    }
                    if chain_joints.len() == DOF {
                        return Err(self.at(
                            j.node,
                            UrdfErrorKind::JointCount {
                                root: root.into(),
                                found: DOF + 1,
                            },
                        ));
                    }
                    let axis = match self.optional_child(j.node, "axis") {
                        Some(a) => self.numbers::<3>(a, "xyz", self.attribute(a, "xyz")?)?,
                        None => [1.0, 0.0, 0.0],
                    };
                    let l = self.child(j.node, "limit")?;
                    let limits = JointLimits {
                        lower: self.number(l, "lower")?,
                        upper: self.number(l, "upper")?,
                        velocity: self.number(l, "velocity")?,
                        acceleration: self.number(l, "acceleration")?,
                    };
                    let (r, p, y) = placed.rotation.euler_angles();
                    let t = placed.translation.vector;
                    let spec = JointSpec {
                        name: j.name.clone(),
                        origin: Origin {
                            xyz: [t.x, t.y, t.z],
                            rpy: [r, p, y],
                        },
                        axis,
                        limits,
                    };
                    // The model's own checks (axis, limits), located at this joint.
                    if let Err(e) = ArmModel::check_joint(&spec) {
                        return Err(self.at(j.node, UrdfErrorKind::Model(e)));
                    }
                    chain_joints.push(spec);
                    fixed = Isometry3::identity();
                    bodies.push(UrdfLink {
                        name: j.child.clone(),
                        collisions: self.collisions(links[j.child.as_str()], &fixed)?,
                    });
                }
                "continuous" => {
                    return Err(self.at(
                        j.node,
                        unsupported(
                            j,
                            kind,
                            "it has no position limits; make it revolute with the real limits",
                        ),
                    ));
                }
                "prismatic" | "floating" | "planar" => {
                    return Err(self.at(
                        j.node,
                        unsupported(j, kind, "an arm model has revolute joints only"),
                    ));
                }
                _ => {
                    return Err(self.at_attribute(
                        j.node,
                        "type",
                        unsupported(j, kind, "not a URDF joint type"),
                    ));
                }
            }
            link = &j.child;
        }
        if visited < link_order.len() {
            // Some link is not on the chain from the root: either on a loop or a second tree.
            let stray = link_order
                .iter()
                .find(|l| **l != root && !self.on_chain(&joints, &children_of, root, l))
                .copied()
                .unwrap_or(root);
            return Err(self.at(links[stray], UrdfErrorKind::Disconnected(stray.into())));
        }
        if chain_joints.len() != DOF {
            return Err(self.at(
                robot,
                UrdfErrorKind::JointCount {
                    root: root.into(),
                    found: chain_joints.len(),
                },
            ));
        }
        let joints: [JointSpec; DOF] = chain_joints.try_into().expect("length checked");
        let links: [UrdfLink; DOF + 1] =
            bodies.try_into().expect("one body per joint, and the root");
        Ok(UrdfArm {
            name,
            joints,
            links,
        })
    }

    fn on_chain(
        &self,
        joints: &[JointNode],
        children_of: &HashMap<&str, usize>,
        root: &str,
        link: &str,
    ) -> bool {
        let mut at = root;
        for _ in 0..=joints.len() {
            if at == link {
                return true;
            }
            match children_of.get(at) {
                Some(&k) => at = &joints[k].child,
                None => return false,
            }
        }
        false
    }

    /// The `<collision>` elements of `link`, placed by `frame` (the link in its body's frame).
    fn collisions(
        &self,
        link: Node<'a, 'input>,
        frame: &Pose,
    ) -> Result<Vec<UrdfCollision>, UrdfError> {
        let mut out = Vec::new();
        for c in link.children().filter(|c| c.has_tag_name("collision")) {
            let origin = frame * self.origin(c)?.to_isometry();
            let g = self.child(c, "geometry")?;
            let shape = g
                .children()
                .find(|s| s.is_element())
                .ok_or_else(|| self.at(g, UrdfErrorKind::BadGeometry))?;
            let geometry = match shape.tag_name().name() {
                "box" => {
                    let size = self.numbers::<3>(shape, "size", self.attribute(shape, "size")?)?;
                    if let Some(v) = size.iter().find(|v| **v <= 0.0) {
                        return Err(self.at_attribute(
                            shape,
                            "size",
                            UrdfErrorKind::NotPositive {
                                element: "box".into(),
                                attribute: "size",
                                value: *v,
                            },
                        ));
                    }
                    UrdfGeometry::Box { size }
                }
                "cylinder" => UrdfGeometry::Cylinder {
                    radius: self.positive(shape, "radius")?,
                    length: self.positive(shape, "length")?,
                },
                "capsule" => UrdfGeometry::Capsule {
                    radius: self.positive(shape, "radius")?,
                    length: self.positive(shape, "length")?,
                },
                "sphere" => UrdfGeometry::Sphere {
                    radius: self.positive(shape, "radius")?,
                },
                "mesh" => UrdfGeometry::Mesh {
                    filename: self.attribute(shape, "filename")?.into(),
                    scale: match shape.attribute("scale") {
                        Some(s) => self.numbers::<3>(shape, "scale", s)?,
                        None => [1.0; 3],
                    },
                },
                _ => return Err(self.at(shape, UrdfErrorKind::BadGeometry)),
            };
            let p = self.doc.text_pos_at(c.range().start);
            out.push(UrdfCollision {
                origin,
                geometry,
                location: UrdfLocation {
                    line: p.row,
                    column: p.col,
                },
            });
        }
        Ok(out)
    }
}

fn duplicate(what: &'static str, name: &str) -> UrdfErrorKind {
    UrdfErrorKind::Duplicate {
        what,
        name: name.into(),
    }
}

fn unsupported(j: &JointNode, kind: &str, why: &'static str) -> UrdfErrorKind {
    UrdfErrorKind::UnsupportedJoint {
        joint: j.name.clone(),
        kind: kind.into(),
        why,
    }
}
