//! The request body under the body timeout: it fails with [`BodyTimeout`] when the
//! body has not all arrived in time, and tells its connection when it has (a
//! connection still receiving its body may be evicted at the cap).

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use super::conn::Conn;
use crate::service::error::BodyTimeout;

/// A request body that must have arrived within the body timeout, and tells its
/// connection when it has.
pub(super) struct DeadlineBody {
    inner: hyper::body::Incoming,
    conn: Arc<Conn>,
    timeout: Duration,
    deadline: Pin<Box<tokio::time::Sleep>>,
    done: bool,
}

impl DeadlineBody {
    pub(super) fn new(
        inner: hyper::body::Incoming,
        conn: Arc<Conn>,
        timeout: Duration,
    ) -> DeadlineBody {
        let done = hyper::body::Body::is_end_stream(&inner);
        if done {
            conn.body_done();
        }
        DeadlineBody {
            inner,
            conn,
            timeout,
            deadline: Box::pin(tokio::time::sleep(timeout)),
            done,
        }
    }

    fn finish(&mut self) {
        if !self.done {
            self.done = true;
            self.conn.body_done();
        }
    }
}

impl hyper::body::Body for DeadlineBody {
    type Data = hyper::body::Bytes;
    type Error = Box<dyn std::error::Error + Send + Sync>;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<hyper::body::Frame<Self::Data>, Self::Error>>> {
        let this = &mut *self;
        match Pin::new(&mut this.inner).poll_frame(cx) {
            Poll::Ready(None) => {
                this.finish();
                Poll::Ready(None)
            }
            Poll::Ready(Some(r)) => {
                if r.is_err() || this.inner.is_end_stream() {
                    this.finish();
                }
                Poll::Ready(Some(r.map_err(Into::into)))
            }
            Poll::Pending if !this.done && this.deadline.as_mut().poll(cx).is_ready() => {
                this.finish();
                Poll::Ready(Some(Err(Box::new(BodyTimeout(this.timeout)))))
            }
            Poll::Pending => Poll::Pending,
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> hyper::body::SizeHint {
        self.inner.size_hint()
    }
}

impl Drop for DeadlineBody {
    fn drop(&mut self) {
        // Not read to its end: nobody waits for the rest, so it is not on its way.
        self.finish();
    }
}
