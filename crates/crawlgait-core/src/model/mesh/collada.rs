//! COLLADA 1.4/1.5 meshes: a small XML tree, then the geometry instanced by the visual scene with its node transforms and units (and the up axis, when asked).

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Matrix4, Rotation3, Unit, Vector3, Vector4};
use xml::reader::{ParserConfig, XmlEvent};

use super::{MAX_NODE_DEPTH, MAX_VERTICES, MAX_XML_DEPTH, UpAxisHandling, parse_finite};

// ---------------------------------------------------------------------------
// A small XML tree for COLLADA

#[derive(Debug)]
pub(super) struct Elem {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<usize>,
    text: String,
}

static EMPTY_ELEM: Elem = Elem {
    name: String::new(),
    attrs: Vec::new(),
    children: Vec::new(),
    text: String::new(),
};

/// Elements whose text content is kept (the others' text is not needed).
pub(super) const TEXT_ELEMENTS: [&str; 6] = [
    "float_array",
    "matrix",
    "translate",
    "rotate",
    "scale",
    "up_axis",
];

pub(super) struct Doc {
    elems: Vec<Elem>,
}

impl Doc {
    fn parse(bytes: &[u8]) -> Result<Doc, String> {
        let reader = ParserConfig::new()
            .cdata_to_characters(true)
            .ignore_comments(true)
            .create_reader(bytes);
        let mut elems: Vec<Elem> = Vec::new();
        let mut stack: Vec<usize> = Vec::new();
        for event in reader {
            match event.map_err(|e| format!("COLLADA: not well-formed XML: {e}"))? {
                XmlEvent::StartElement {
                    name, attributes, ..
                } => {
                    if stack.len() >= MAX_XML_DEPTH {
                        return Err(format!(
                            "COLLADA: XML elements nested deeper than {MAX_XML_DEPTH}"
                        ));
                    }
                    if stack.is_empty() && !elems.is_empty() {
                        return Err("COLLADA: more than one root element".to_string());
                    }
                    let index = elems.len();
                    elems.push(Elem {
                        name: name.local_name,
                        attrs: attributes
                            .into_iter()
                            .map(|a| (a.name.local_name, a.value))
                            .collect(),
                        children: Vec::new(),
                        text: String::new(),
                    });
                    if let Some(parent) = stack.last().and_then(|&p| elems.get_mut(p)) {
                        parent.children.push(index);
                    }
                    stack.push(index);
                }
                XmlEvent::EndElement { .. } => {
                    stack.pop();
                }
                XmlEvent::Characters(text) | XmlEvent::CData(text) => {
                    if let Some(top) = stack.last().and_then(|&p| elems.get_mut(p)) {
                        if TEXT_ELEMENTS.contains(&top.name.as_str()) {
                            if !top.text.is_empty() {
                                top.text.push(' ');
                            }
                            top.text.push_str(&text);
                        }
                    }
                }
                XmlEvent::EndDocument => break,
                _ => {}
            }
        }
        if elems.is_empty() {
            return Err("COLLADA: the document has no root element".to_string());
        }
        Ok(Doc { elems })
    }

    fn el(&self, index: usize) -> &Elem {
        self.elems.get(index).unwrap_or(&EMPTY_ELEM)
    }

    fn name(&self, index: usize) -> &str {
        &self.el(index).name
    }

    fn attr(&self, index: usize, key: &str) -> Option<&str> {
        self.el(index)
            .attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn children_named<'a>(
        &'a self,
        index: usize,
        name: &'a str,
    ) -> impl Iterator<Item = usize> + 'a {
        self.el(index)
            .children
            .iter()
            .copied()
            .filter(move |&c| self.name(c) == name)
    }

    fn child(&self, index: usize, name: &str) -> Option<usize> {
        self.children_named(index, name).next()
    }

    /// Describes an element for messages: `<name id="...">`.
    fn describe(&self, index: usize) -> String {
        match self.attr(index, "id") {
            Some(id) => format!("<{} id=\"{id}\">", self.name(index)),
            None => format!("<{}>", self.name(index)),
        }
    }
}

// ---------------------------------------------------------------------------
// COLLADA

pub(super) struct Collada<'a> {
    doc: &'a Doc,
    /// Element index by `id`, first occurrence wins.
    ids: BTreeMap<&'a str, usize>,
    /// Positions already read, by `<geometry>` element index.
    geometry_cache: BTreeMap<usize, Vec<Vector3<f64>>>,
    out: Vec<Vector3<f64>>,
    instanced: bool,
}

pub(super) fn parse_collada(
    bytes: &[u8],
    up_axis: UpAxisHandling,
) -> Result<Vec<Vector3<f64>>, String> {
    let doc = Doc::parse(bytes)?;
    let root = 0;
    if doc.name(root) != "COLLADA" {
        return Err(format!(
            "COLLADA: the root element is <{}>, not <COLLADA>",
            doc.name(root)
        ));
    }
    let mut ids = BTreeMap::new();
    for (index, elem) in doc.elems.iter().enumerate() {
        if let Some((_, id)) = elem.attrs.iter().find(|(k, _)| k == "id") {
            ids.entry(id.as_str()).or_insert(index);
        }
    }

    let mut meter = 1.0;
    let mut up = 'Y';
    if let Some(asset) = doc.child(root, "asset") {
        if let Some(unit) = doc.child(asset, "unit") {
            if let Some(text) = doc.attr(unit, "meter") {
                meter = parse_finite(text.trim())
                    .filter(|m| *m > 0.0)
                    .ok_or_else(|| {
                        format!("COLLADA: <unit meter=\"{text}\"> is not a positive number")
                    })?;
            }
        }
        if let Some(axis) = doc.child(asset, "up_axis") {
            up = match doc.el(axis).text.trim() {
                "X_UP" => 'X',
                "Y_UP" => 'Y',
                "Z_UP" => 'Z',
                other => {
                    return Err(format!(
                        "COLLADA: <up_axis> is \"{other}\", expected X_UP, Y_UP or Z_UP"
                    ));
                }
            };
        }
    }

    let mut reader = Collada {
        doc: &doc,
        ids,
        geometry_cache: BTreeMap::new(),
        out: Vec::new(),
        instanced: false,
    };
    reader.walk_scene(root)?;
    if !reader.instanced {
        reader.out.clear();
        let geometries: Vec<usize> = doc
            .children_named(root, "library_geometries")
            .flat_map(|lib| doc.children_named(lib, "geometry"))
            .collect();
        for geometry in geometries {
            reader.emit_geometry(geometry, &Matrix4::identity())?;
        }
    }

    let axes = match (up_axis, up) {
        (UpAxisHandling::ConvertToZUp, 'Y') => {
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
        }
        (UpAxisHandling::ConvertToZUp, 'X') => {
            Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0)
        }
        _ => Matrix3::identity(),
    };
    let convert = axes * meter;
    let mut out = reader.out;
    for p in &mut out {
        *p = convert * *p;
        if !p.iter().all(|c| c.is_finite()) {
            return Err("COLLADA: a transformed vertex position is not finite".to_string());
        }
    }
    Ok(out)
}

/// Strips the `#` of a same-document URL reference.
pub(super) fn local_reference<'s>(url: &'s str, what: &str) -> Result<&'s str, String> {
    url.strip_prefix('#').ok_or_else(|| {
        format!("COLLADA: {what} url \"{url}\" is not a same-document \"#id\" reference")
    })
}

/// Parses whitespace-separated finite numbers.
pub(super) fn parse_numbers(text: &str, what: &str) -> Result<Vec<f64>, String> {
    text.split_whitespace()
        .enumerate()
        .map(|(i, t)| {
            parse_finite(t)
                .ok_or_else(|| format!("COLLADA: {what}: item {i} \"{t}\" is not a finite number"))
        })
        .collect()
}

pub(super) fn parse_count(
    text: Option<&str>,
    what: &str,
    default: Option<usize>,
) -> Result<usize, String> {
    match text {
        Some(t) => t
            .trim()
            .parse::<usize>()
            .map_err(|_| format!("COLLADA: {what} \"{t}\" is not a non-negative integer")),
        None => default.ok_or_else(|| format!("COLLADA: {what} is missing")),
    }
}

impl Collada<'_> {
    fn walk_scene(&mut self, root: usize) -> Result<(), String> {
        let doc = self.doc;
        let scenes: Vec<usize> = doc
            .children_named(root, "library_visual_scenes")
            .flat_map(|lib| doc.children_named(lib, "visual_scene"))
            .collect();
        let named = doc
            .child(root, "scene")
            .and_then(|s| doc.child(s, "instance_visual_scene"));
        let scene = match named {
            Some(instance) => {
                let url = doc.attr(instance, "url").unwrap_or_default();
                let id = local_reference(url, "<instance_visual_scene>")?;
                let found = scenes
                    .iter()
                    .copied()
                    .find(|&s| doc.attr(s, "id") == Some(id));
                Some(found.ok_or_else(|| {
                    format!(
                        "COLLADA: <instance_visual_scene url=\"{url}\"> names no <visual_scene>"
                    )
                })?)
            }
            None => scenes.first().copied(),
        };
        if let Some(scene) = scene {
            let nodes: Vec<usize> = doc.children_named(scene, "node").collect();
            for node in nodes {
                self.walk_node(node, &Matrix4::identity(), 0)?;
            }
        }
        Ok(())
    }

    fn walk_node(
        &mut self,
        node: usize,
        parent: &Matrix4<f64>,
        depth: usize,
    ) -> Result<(), String> {
        if depth > MAX_NODE_DEPTH {
            return Err(format!(
                "COLLADA: nodes nested (or instanced) deeper than {MAX_NODE_DEPTH}; \
                 is there an <instance_node> cycle?"
            ));
        }
        let doc = self.doc;
        let mut local = Matrix4::identity();
        for &child in &doc.el(node).children {
            if let Some(m) = self.transform_element(child, node)? {
                local *= m;
            }
        }
        let transform = parent * local;
        for &child in &doc.el(node).children {
            match doc.name(child) {
                "instance_geometry" => {
                    let url = doc.attr(child, "url").unwrap_or_default();
                    let id = local_reference(url, "<instance_geometry>")?;
                    let geometry = self
                        .ids
                        .get(id)
                        .copied()
                        .filter(|&g| doc.name(g) == "geometry")
                        .ok_or_else(|| {
                            format!(
                                "COLLADA: <instance_geometry url=\"{url}\"> names no <geometry>"
                            )
                        })?;
                    self.instanced = true;
                    self.emit_geometry(geometry, &transform)?;
                }
                "node" => self.walk_node(child, &transform, depth + 1)?,
                "instance_node" => {
                    let url = doc.attr(child, "url").unwrap_or_default();
                    let id = local_reference(url, "<instance_node>")?;
                    let target = self
                        .ids
                        .get(id)
                        .copied()
                        .filter(|&n| doc.name(n) == "node")
                        .ok_or_else(|| {
                            format!("COLLADA: <instance_node url=\"{url}\"> names no <node>")
                        })?;
                    self.walk_node(target, &transform, depth + 1)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The matrix of a transform element, or `None` for other elements.
    fn transform_element(&self, elem: usize, node: usize) -> Result<Option<Matrix4<f64>>, String> {
        let doc = self.doc;
        let name = doc.name(elem);
        if !matches!(
            name,
            "matrix" | "translate" | "scale" | "rotate" | "lookat" | "skew"
        ) {
            return Ok(None);
        }
        let what = format!("<{name}> of {}", doc.describe(node));
        let numbers = |expected: usize| -> Result<Vec<f64>, String> {
            let values = parse_numbers(&doc.el(elem).text, &what)?;
            if values.len() != expected {
                return Err(format!(
                    "COLLADA: {what} has {} numbers, expected {expected}",
                    values.len()
                ));
            }
            Ok(values)
        };
        let matrix = match name {
            "matrix" => {
                let v = numbers(16)?;
                Matrix4::from_fn(|r, c| v.get(4 * r + c).copied().unwrap_or(0.0))
            }
            "translate" => match numbers(3)?.as_slice() {
                &[x, y, z] => Matrix4::new_translation(&Vector3::new(x, y, z)),
                _ => Matrix4::identity(),
            },
            "scale" => match numbers(3)?.as_slice() {
                &[x, y, z] => Matrix4::new_nonuniform_scaling(&Vector3::new(x, y, z)),
                _ => Matrix4::identity(),
            },
            "rotate" => match numbers(4)?.as_slice() {
                &[x, y, z, degrees] => match Unit::try_new(Vector3::new(x, y, z), 0.0) {
                    Some(axis) => {
                        Rotation3::from_axis_angle(&axis, degrees.to_radians()).to_homogeneous()
                    }
                    None if degrees == 0.0 => Matrix4::identity(),
                    None => return Err(format!("COLLADA: {what} has a zero rotation axis")),
                },
                _ => Matrix4::identity(),
            },
            "lookat" | "skew" => {
                return Err(format!("COLLADA: {what} is not supported"));
            }
            _ => return Ok(None),
        };
        Ok(Some(matrix))
    }

    fn emit_geometry(&mut self, geometry: usize, transform: &Matrix4<f64>) -> Result<(), String> {
        if !self.geometry_cache.contains_key(&geometry) {
            let positions = self.geometry_positions(geometry)?;
            self.geometry_cache.insert(geometry, positions);
        }
        let positions = self
            .geometry_cache
            .get(&geometry)
            .map(Vec::as_slice)
            .unwrap_or_default();
        if self.out.len().saturating_add(positions.len()) > MAX_VERTICES {
            return Err(format!(
                "COLLADA: the scene instantiates more than {MAX_VERTICES} vertices"
            ));
        }
        self.out.extend(positions.iter().map(|p| {
            let h = transform * Vector4::new(p.x, p.y, p.z, 1.0);
            Vector3::new(h.x, h.y, h.z)
        }));
        Ok(())
    }

    fn geometry_positions(&self, geometry: usize) -> Result<Vec<Vector3<f64>>, String> {
        let doc = self.doc;
        let here = doc.describe(geometry);
        let Some(mesh) = doc.child(geometry, "mesh") else {
            // Splines, B-reps and convex hulls of other meshes carry no
            // vertex list of their own.
            return Ok(Vec::new());
        };
        let vertices = doc
            .child(mesh, "vertices")
            .ok_or_else(|| format!("COLLADA: the <mesh> of {here} has no <vertices>"))?;
        let input = doc
            .children_named(vertices, "input")
            .find(|&i| doc.attr(i, "semantic") == Some("POSITION"))
            .ok_or_else(|| {
                format!("COLLADA: the <vertices> of {here} has no <input semantic=\"POSITION\">")
            })?;
        let url = doc.attr(input, "source").unwrap_or_default();
        let id = local_reference(url, "<input semantic=\"POSITION\">")?;
        let source = doc
            .children_named(mesh, "source")
            .find(|&s| doc.attr(s, "id") == Some(id))
            .or_else(|| {
                self.ids
                    .get(id)
                    .copied()
                    .filter(|&s| doc.name(s) == "source")
            })
            .ok_or_else(|| {
                format!(
                    "COLLADA: <input semantic=\"POSITION\" source=\"{url}\"> of {here} \
                     names no <source>"
                )
            })?;
        self.source_positions(source)
    }

    fn source_positions(&self, source: usize) -> Result<Vec<Vector3<f64>>, String> {
        let doc = self.doc;
        let here = doc.describe(source);
        let array = doc
            .child(source, "float_array")
            .ok_or_else(|| format!("COLLADA: {here} has no <float_array>"))?;
        let array_name = doc.describe(array);
        let values = parse_numbers(&doc.el(array).text, &array_name)?;
        if let Some(text) = doc.attr(array, "count") {
            let count = parse_count(Some(text), &format!("{array_name} count"), None)?;
            if count != values.len() {
                return Err(format!(
                    "COLLADA: {array_name} count {count} but {} numbers",
                    values.len()
                ));
            }
        }
        let accessor = doc
            .child(source, "technique_common")
            .and_then(|t| doc.child(t, "accessor"));
        let (count, stride, offset, components) = match accessor {
            Some(acc) => {
                let count = parse_count(doc.attr(acc, "count"), "<accessor> count", None)?;
                let stride = parse_count(doc.attr(acc, "stride"), "<accessor> stride", Some(1))?;
                let offset = parse_count(doc.attr(acc, "offset"), "<accessor> offset", Some(0))?;
                let params: Vec<usize> = doc.children_named(acc, "param").collect();
                let named: Vec<usize> = params
                    .iter()
                    .enumerate()
                    .filter(|&(_, &p)| doc.attr(p, "name").is_some_and(|n| !n.is_empty()))
                    .map(|(i, _)| i)
                    .collect();
                let components = if params.is_empty() {
                    vec![0, 1, 2]
                } else {
                    named
                };
                if components.len() < 3 {
                    return Err(format!(
                        "COLLADA: the <accessor> of {here} binds {} values per vertex, \
                         a position needs 3",
                        components.len()
                    ));
                }
                if params.len().max(3) > stride {
                    return Err(format!(
                        "COLLADA: the <accessor> of {here} has stride {stride}, \
                         smaller than its {} values per vertex",
                        params.len().max(3)
                    ));
                }
                (count, stride, offset, components)
            }
            None => {
                if values.len() % 3 != 0 {
                    return Err(format!(
                        "COLLADA: {here} has no <accessor> and {} numbers, not a multiple of 3",
                        values.len()
                    ));
                }
                (values.len() / 3, 3, 0, vec![0, 1, 2])
            }
        };
        // The last vertex needs its values up to the last component used.
        let last = components.iter().copied().max().unwrap_or(2);
        let needed = match count {
            0 => 0,
            _ => (count - 1)
                .checked_mul(stride)
                .and_then(|n| n.checked_add(offset))
                .and_then(|n| n.checked_add(last + 1))
                .unwrap_or(usize::MAX),
        };
        if needed > values.len() {
            return Err(format!(
                "COLLADA: the <accessor> of {here} needs {needed} numbers (count {count}, \
                 stride {stride}, offset {offset}) but {array_name} has {}",
                values.len()
            ));
        }
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let base = offset + i * stride;
            let get = |k: usize| {
                components
                    .get(k)
                    .and_then(|&c| values.get(base + c))
                    .copied()
                    .unwrap_or(0.0)
            };
            out.push(Vector3::new(get(0), get(1), get(2)));
        }
        Ok(out)
    }
}
