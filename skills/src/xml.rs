//! Reading BehaviorTree.CPP v4 XML into templates, and writing XML back.
//!
//! This module only checks the document's shape; [`crate::TreeLibrary`] checks
//! node types, ports and subtree references once every file is read.

use crate::NodeCategory;
use crate::error::{LoadError, LoadErrorKind as K};
use crate::ports::{PortDirection, PortSpec, PortType};

/// One element of a `<BehaviorTree>`, as written.
#[derive(Debug, Clone)]
pub(crate) struct XNode {
    /// The tag as written (`Sequence`, `Action`, `SubTree`).
    pub tag: String,
    /// The node type, or the subtree ID for `<SubTree>`.
    pub kind: String,
    /// Whether this is a `<SubTree>` reference.
    pub is_subtree: bool,
    /// The `name` attribute.
    pub name: Option<String>,
    /// Every other attribute: port name and value as written.
    pub ports: Vec<(String, String)>,
    /// `_autoremap="true"` on a `<SubTree>`.
    pub autoremap: bool,
    /// Child elements.
    pub children: Vec<XNode>,
    /// 1-based line.
    pub line: u32,
}

/// One `<BehaviorTree>`.
#[derive(Debug, Clone)]
pub(crate) struct TreeTemplate {
    pub id: String,
    pub file: String,
    pub line: u32,
    pub root: XNode,
}

/// One entry of a `<TreeNodesModel>`.
#[derive(Debug, Clone)]
pub(crate) struct ModelEntry {
    pub category: NodeCategory,
    pub id: String,
    pub ports: Vec<PortSpec>,
    pub description: String,
    pub line: u32,
    pub tag: String,
}

/// Everything one file holds.
#[derive(Debug, Clone)]
pub(crate) struct ParsedFile {
    pub file: String,
    pub trees: Vec<TreeTemplate>,
    pub models: Vec<ModelEntry>,
}

fn line_of(doc: &roxmltree::Document<'_>, node: roxmltree::Node<'_, '_>) -> u32 {
    doc.text_pos_at(node.range().start).row
}

struct Ctx<'a, 'i> {
    file: &'a str,
    doc: &'a roxmltree::Document<'i>,
}

impl Ctx<'_, '_> {
    fn err(&self, node: roxmltree::Node<'_, '_>, kind: K, msg: impl Into<String>) -> LoadError {
        LoadError::new(
            self.file,
            line_of(self.doc, node),
            node.tag_name().name(),
            kind,
            msg,
        )
    }

    /// Element children, refusing stray text.
    fn elements<'n, 'i2>(
        &self,
        node: roxmltree::Node<'n, 'i2>,
    ) -> Result<Vec<roxmltree::Node<'n, 'i2>>, LoadError> {
        let mut out = Vec::new();
        for child in node.children() {
            if child.is_element() {
                out.push(child);
            } else if child.is_text() && child.text().is_some_and(|t| !t.trim().is_empty()) {
                return Err(self.err(node, K::Format, "unexpected text inside the element"));
            }
        }
        Ok(out)
    }
}

/// Parses one file's text.
pub(crate) fn parse_file(file: &str, text: &str) -> Result<ParsedFile, LoadError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        LoadError::new(
            file,
            e.pos().row,
            "",
            K::Xml,
            format!("not well-formed XML: {e}"),
        )
    })?;
    let cx = Ctx { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "root" {
        return Err(cx.err(
            root,
            K::Format,
            "the document element must be <root BTCPP_format=\"4\">",
        ));
    }
    match root.attribute("BTCPP_format") {
        Some("4") => {}
        Some(other) => {
            return Err(cx.err(
                root,
                K::Format,
                format!("BTCPP_format is {other:?}; only \"4\" is supported"),
            ));
        }
        None => return Err(cx.err(root, K::Format, "missing BTCPP_format=\"4\"")),
    }
    for attr in root.attributes() {
        if !matches!(attr.name(), "BTCPP_format" | "main_tree_to_execute") {
            return Err(cx.err(
                root,
                K::Format,
                format!("unexpected attribute {:?}", attr.name()),
            ));
        }
    }
    let mut parsed = ParsedFile {
        file: file.to_string(),
        trees: Vec::new(),
        models: Vec::new(),
    };
    for el in cx.elements(root)? {
        match el.tag_name().name() {
            "BehaviorTree" => parsed.trees.push(parse_tree(&cx, el)?),
            "TreeNodesModel" => parse_model(&cx, el, &mut parsed.models)?,
            other => {
                return Err(cx.err(el, K::Format, format!(
                    "unexpected element <{other}> in <root>; expected <BehaviorTree> or <TreeNodesModel>"
                )));
            }
        }
    }
    Ok(parsed)
}

fn parse_tree(cx: &Ctx<'_, '_>, el: roxmltree::Node<'_, '_>) -> Result<TreeTemplate, LoadError> {
    let id = el
        .attribute("ID")
        .filter(|s| !s.trim().is_empty())
        .ok_or_else(|| cx.err(el, K::Format, "<BehaviorTree> needs an ID"))?;
    for attr in el.attributes() {
        if !matches!(attr.name(), "ID" | "_description") {
            return Err(cx.err(
                el,
                K::Format,
                format!("unexpected attribute {:?}", attr.name()),
            ));
        }
    }
    let children = cx.elements(el)?;
    if children.len() != 1 {
        return Err(cx.err(
            el,
            K::ChildCount,
            format!(
                "<BehaviorTree ID=\"{id}\"> must have exactly one root node, has {}",
                children.len()
            ),
        ));
    }
    Ok(TreeTemplate {
        id: id.to_string(),
        file: cx.file.to_string(),
        line: line_of(cx.doc, el),
        root: parse_node(cx, children[0])?,
    })
}

fn parse_node(cx: &Ctx<'_, '_>, el: roxmltree::Node<'_, '_>) -> Result<XNode, LoadError> {
    let tag = el.tag_name().name().to_string();
    let explicit = matches!(
        tag.as_str(),
        "Action" | "Condition" | "Control" | "Decorator"
    );
    let is_subtree = tag == "SubTree";
    let kind = if explicit || is_subtree {
        el.attribute("ID")
            .filter(|s| !s.trim().is_empty())
            .ok_or_else(|| {
                cx.err(
                    el,
                    K::Format,
                    format!("<{tag}> needs an ID naming the node type"),
                )
            })?
            .to_string()
    } else {
        tag.clone()
    };
    let mut node = XNode {
        tag,
        kind,
        is_subtree,
        name: None,
        ports: Vec::new(),
        autoremap: false,
        children: Vec::new(),
        line: line_of(cx.doc, el),
    };
    for attr in el.attributes() {
        match attr.name() {
            "name" => node.name = Some(attr.value().to_string()),
            "ID" if explicit || is_subtree => {}
            "_description" => {}
            "_autoremap" if is_subtree => {
                node.autoremap = match attr.value() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    v => {
                        return Err(cx.err(
                            el,
                            K::BadPortValue,
                            format!("_autoremap is {v:?}, not true or false"),
                        ));
                    }
                }
            }
            other if other.starts_with('_') => {
                return Err(cx.err(el, K::Format, format!(
                    "attribute {other:?} (a BehaviorTree.CPP scripting or pre/post condition) is not supported"
                )));
            }
            other => node
                .ports
                .push((other.to_string(), attr.value().to_string())),
        }
    }
    for child in cx.elements(el)? {
        node.children.push(parse_node(cx, child)?);
    }
    Ok(node)
}

fn parse_model(
    cx: &Ctx<'_, '_>,
    el: roxmltree::Node<'_, '_>,
    out: &mut Vec<ModelEntry>,
) -> Result<(), LoadError> {
    for entry in cx.elements(el)? {
        let tag = entry.tag_name().name();
        let category = NodeCategory::from_name(tag).ok_or_else(|| {
            cx.err(entry, K::Format, format!(
                "unexpected <{tag}> in <TreeNodesModel>; expected Action, Condition, Control, Decorator or SubTree"
            ))
        })?;
        let id = entry
            .attribute("ID")
            .filter(|s| !s.trim().is_empty())
            .ok_or_else(|| {
                cx.err(
                    entry,
                    K::Format,
                    format!("<{tag}> in <TreeNodesModel> needs an ID"),
                )
            })?;
        let mut model = ModelEntry {
            category,
            id: id.to_string(),
            ports: Vec::new(),
            description: String::new(),
            line: line_of(cx.doc, entry),
            tag: tag.to_string(),
        };
        for item in cx.elements(entry)? {
            let item_tag = item.tag_name().name();
            if item_tag == "MetadataFields" {
                for meta in cx.elements(item)? {
                    if let Some(d) = meta.attribute("description") {
                        model.description = d.to_string();
                    }
                }
                continue;
            }
            let direction = PortDirection::from_model_element(item_tag).ok_or_else(|| {
                cx.err(
                    item,
                    K::Format,
                    format!("unexpected <{item_tag}> in a node model"),
                )
            })?;
            let name = item
                .attribute("name")
                .ok_or_else(|| cx.err(item, K::Format, "a port needs a name"))?;
            let type_name = item.attribute("type").unwrap_or("std::string");
            let port_type = PortType::from_name(type_name).ok_or_else(|| {
                cx.err(
                    item,
                    K::Format,
                    format!("port {name:?} has unknown type {type_name:?}"),
                )
            })?;
            model.ports.push(PortSpec {
                name: name.to_string(),
                direction,
                port_type,
                default: item.attribute("default").map(str::to_string),
                description: item.text().unwrap_or("").trim().to_string(),
            });
        }
        out.push(model);
    }
    Ok(())
}

/// Escapes text for an XML attribute value or element text.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Writes one `<TreeNodesModel>` entry.
pub(crate) fn write_model_entry(
    out: &mut String,
    category: NodeCategory,
    id: &str,
    description: &str,
    ports: &[PortSpec],
) {
    let tag = category.name();
    out.push_str(&format!("    <{tag} ID=\"{}\">\n", escape(id)));
    if !description.is_empty() {
        out.push_str(&format!(
            "      <MetadataFields><Metadata description=\"{}\"/></MetadataFields>\n",
            escape(description)
        ));
    }
    for p in ports {
        let mut attrs = format!(
            "name=\"{}\" type=\"{}\"",
            escape(&p.name),
            escape(p.port_type.name())
        );
        if let Some(d) = &p.default {
            attrs.push_str(&format!(" default=\"{}\"", escape(d)));
        }
        out.push_str(&format!(
            "      <{el} {attrs}>{}</{el}>\n",
            escape(&p.description),
            el = p.direction.model_element()
        ));
    }
    out.push_str(&format!("    </{tag}>\n"));
}
