//! The connection's byte stream: counts what it receives into the connection's
//! record (for the header and idle timeouts), and rewrites the error answers hyper
//! writes by itself, below the router, as problem details with the security headers.

use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;

use super::conn::Conn;

/// A TCP stream that counts the bytes it receives into its connection's record, and
/// rewrites the error answers hyper writes by itself as problem details.
pub(super) struct Counted {
    inner: TcpStream,
    conn: Arc<Conn>,
    /// Once hyper writes an answer of its own: the problem-details answer sent instead,
    /// and how much of it is written. What hyper writes after it is dropped (hyper
    /// closes the connection after such an error).
    rewritten: Option<(Vec<u8>, usize)>,
}

impl Counted {
    pub(super) fn new(inner: TcpStream, conn: Arc<Conn>) -> Counted {
        Counted {
            inner,
            conn,
            rewritten: None,
        }
    }

    /// Whether `buf` starts an answer of hyper's own: a final answer's head when no
    /// answer of the router's is due (each request that reached the router is owed
    /// one), without the headers every answer of the router's carries.
    fn starts_own_answer(&self, buf: &[u8]) -> bool {
        if !buf.starts_with(b"HTTP/1.") || buf.get(9) == Some(&b'1') {
            // Not a head, or an interim one (100 Continue).
            return false;
        }
        if self.conn.answer_written() {
            return false;
        }
        let head_end = buf
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .unwrap_or(buf.len());
        !buf[..head_end]
            .to_ascii_lowercase()
            .windows(23)
            .any(|w| w == b"x-content-type-options:")
    }

    /// Writes what is left of the rewritten answer; ready once it is all written.
    fn poll_rewritten(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        while let Some((bytes, at)) = &mut self.rewritten {
            if *at >= bytes.len() {
                break;
            }
            match Pin::new(&mut self.inner).poll_write(cx, &bytes[*at..]) {
                Poll::Ready(Ok(0)) => return Poll::Ready(Err(io::ErrorKind::WriteZero.into())),
                Poll::Ready(Ok(n)) => *at += n,
                Poll::Ready(Err(e)) => return Poll::Ready(Err(e)),
                Poll::Pending => return Poll::Pending,
            }
        }
        Poll::Ready(Ok(()))
    }

    /// Takes over a write: the first of hyper's own answer turns into a problem, the
    /// rest is dropped. All of `len` counts as written.
    fn take_over(
        &mut self,
        cx: &mut Context<'_>,
        first: &[u8],
        len: usize,
    ) -> Poll<io::Result<usize>> {
        if self.rewritten.is_none() {
            self.rewritten = Some((problem_for(first), 0));
        }
        match self.poll_rewritten(cx) {
            Poll::Ready(Ok(())) => Poll::Ready(Ok(len)),
            Poll::Ready(Err(e)) => Poll::Ready(Err(e)),
            // Queued: the rest goes out on the next write or flush.
            Poll::Pending => Poll::Ready(Ok(len)),
        }
    }
}

/// The problem-details answer for hyper's own answer that starts with `head`.
fn problem_for(head: &[u8]) -> Vec<u8> {
    let code = head
        .get(9..12)
        .and_then(|c| std::str::from_utf8(c).ok())
        .and_then(|c| c.parse::<u16>().ok())
        .and_then(|c| axum::http::StatusCode::from_u16(c).ok())
        .unwrap_or(axum::http::StatusCode::BAD_REQUEST);
    let (slug, detail) = match code.as_u16() {
        414 => (
            "uri-too-long",
            "the request's URI is over the server's limit",
        ),
        431 => (
            "headers-too-large",
            "the request has more headers, or longer ones, than the server takes",
        ),
        408 => ("timeout", "the request's headers did not arrive in time"),
        _ => (
            "malformed-request",
            "the request is not HTTP/1.1 the server can read (its request line, a header, \
             Content-Length, or bytes that are not HTTP, such as TLS)",
        ),
    };
    metrics::counter!("sead_http_requests_total", "route" => "unparsed", "method" => "other", "status" => code.as_u16().to_string()).increment(1);
    let title = code.canonical_reason().unwrap_or("Error");
    let body = serde_json::to_string(&crate::service::error::Problem {
        kind: format!("urn:sead-planner:problem:{slug}"),
        title: title.to_string(),
        status: code.as_u16(),
        detail: detail.to_string(),
        errors: Vec::new(),
    })
    .expect("a problem serialises");
    format!(
        "HTTP/1.1 {} {title}\r\ncontent-type: {}\r\ncontent-length: {}\r\n\
         x-content-type-options: nosniff\r\nreferrer-policy: no-referrer\r\n\
         connection: close\r\n\r\n{body}",
        code.as_u16(),
        crate::service::error::PROBLEM_JSON,
        body.len(),
    )
    .into_bytes()
}

impl AsyncRead for Counted {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let r = Pin::new(&mut self.inner).poll_read(cx, buf);
        let n = buf.filled().len() - before;
        if n > 0 {
            self.conn.received(n);
        }
        r
    }
}

impl AsyncWrite for Counted {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        if self.rewritten.is_some() || self.starts_own_answer(buf) {
            return self.take_over(cx, buf, buf.len());
        }
        Pin::new(&mut self.inner).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        std::task::ready!(self.poll_rewritten(cx))?;
        Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        std::task::ready!(self.poll_rewritten(cx))?;
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let first = bufs
            .iter()
            .find(|b| !b.is_empty())
            .map_or(&[][..], |b| &b[..]);
        if self.rewritten.is_some() || self.starts_own_answer(first) {
            let len = bufs.iter().map(|b| b.len()).sum();
            let first = first.to_vec();
            return self.take_over(cx, &first, len);
        }
        Pin::new(&mut self.inner).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }
}
