//! The runner's XML files (the OSP system structure, the SSP's `.ssd` and `.ssv`) written
//! with quick-xml, which escapes names and attribute values; laid out one element per line,
//! two spaces per level, a leaf element with one empty child on one line
//! (`<ssd:Connector ...><ssc:Real/></ssd:Connector>`).

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

/// One XML document being written.
pub struct Document {
    w: Writer<Vec<u8>>,
    depth: usize,
}

fn element<'a>(name: &'a str, attributes: &[(&'a str, &'a str)]) -> BytesStart<'a> {
    BytesStart::new(name).with_attributes(attributes.iter().copied())
}

impl Document {
    /// The XML declaration (version 1.0, UTF-8) and a comment saying where the file comes from.
    pub fn new(comment: &str) -> Document {
        let mut d = Document::new_without_comment();
        d.event(Event::Comment(BytesText::from_escaped(format!(" {comment} "))));
        d.newline();
        d
    }

    /// The XML declaration only.
    pub fn new_without_comment() -> Document {
        let mut d = Document { w: Writer::new(Vec::new()), depth: 0 };
        d.event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
        d.newline();
        d
    }

    // Writing into memory cannot fail.
    fn event(&mut self, e: Event<'_>) {
        self.w.write_event(e).expect("writing XML into memory");
    }

    fn indent(&mut self) {
        self.w.get_mut().extend(std::iter::repeat_n(b' ', 2 * self.depth));
    }

    fn newline(&mut self) {
        self.w.get_mut().push(b'\n');
    }

    /// `<name attributes>` on its own line; its children follow one level deeper.
    pub fn open(&mut self, name: &str, attributes: &[(&str, &str)]) {
        self.indent();
        self.event(Event::Start(element(name, attributes)));
        self.newline();
        self.depth += 1;
    }

    /// `</name>`, closing the last [`open`](Self::open).
    pub fn close(&mut self, name: &str) {
        self.depth -= 1;
        self.indent();
        self.event(Event::End(BytesEnd::new(name)));
        self.newline();
    }

    /// `<name attributes/>` on its own line.
    pub fn empty(&mut self, name: &str, attributes: &[(&str, &str)]) {
        self.indent();
        self.event(Event::Empty(element(name, attributes)));
        self.newline();
    }

    /// `<name>text</name>` on its own line.
    pub fn text(&mut self, name: &str, text: &str) {
        self.indent();
        self.event(Event::Start(BytesStart::new(name)));
        self.event(Event::Text(BytesText::new(text)));
        self.event(Event::End(BytesEnd::new(name)));
        self.newline();
    }

    /// `<name attributes><child child_attributes/></name>` on one line.
    pub fn wrapping(
        &mut self,
        name: &str,
        attributes: &[(&str, &str)],
        child: &str,
        child_attributes: &[(&str, &str)],
    ) {
        self.indent();
        self.event(Event::Start(element(name, attributes)));
        self.event(Event::Empty(element(child, child_attributes)));
        self.event(Event::End(BytesEnd::new(name)));
        self.newline();
    }

    /// The document's text (every element closed).
    pub fn finish(self) -> String {
        debug_assert_eq!(self.depth, 0, "an element left open");
        String::from_utf8(self.w.into_inner()).expect("quick-xml writes the UTF-8 it is given")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_values_are_escaped_and_laid_out_by_level() {
        let mut d = Document::new("test");
        d.open("a", &[("x", "1 < 2 & \"3\"")]);
        d.text("b", "c&d");
        d.wrapping("e", &[("n", "v")], "f", &[]);
        d.close("a");
        assert_eq!(
            d.finish(),
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- test -->\n<a x=\"1 &lt; 2 &amp; &quot;3&quot;\">\n  \
             <b>c&amp;d</b>\n  <e n=\"v\"><f/></e>\n</a>\n"
        );
    }
}
