//! `cablebt tree watch [--server ADDR] [EXECUTION]`: the live tree of an
//! execution in the terminal (ratatui). Connects (TLS when the address is
//! `https://` or a CA is given, a client certificate for mutual TLS, the
//! bearer token from `--token` or `CABLEBT_TOKEN`), picks the running or newest
//! execution when none is named, reads its tree and follows its events; the
//! view is [`cablebt::inspect::tui::draw`] of the model they build. `q` (or
//! Esc, Ctrl-C) quits; when the execution ends the result is shown for a moment
//! and printed after the terminal is restored (also on an error).

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use cablebt::inspect::tui::{WatchModel, draw};
use cablebt_proto::v1;
use cablebt_proto::v1::skill_server_client::SkillServerClient;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use tonic::metadata::MetadataValue;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Endpoint, Identity};

/// The environment variable the token is read from without `--token`.
pub(crate) const TOKEN_ENV: &str = "CABLEBT_TOKEN";

/// How long the result stays on screen before the command exits.
const RESULT_HOLD: Duration = Duration::from_secs(2);

/// How often the view is redrawn while nothing happens.
const REDRAW: Duration = Duration::from_millis(100);

/// How to reach a server: the options every client command takes.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct ClientArgs {
    /// The server: `host:port`, `http://host:port`, or `https://host:port`
    /// for TLS.
    #[arg(long, default_value = "127.0.0.1:50051")]
    pub(crate) server: String,
    /// The bearer token, if the server wants one (default: $CABLEBT_TOKEN).
    #[arg(long)]
    pub(crate) token: Option<String>,
    /// The CA certificate (PEM) the server's certificate must chain to;
    /// implies TLS.
    #[arg(long)]
    pub(crate) ca_cert: Option<PathBuf>,
    /// This client's certificate (PEM), for mutual TLS (with --client-key).
    #[arg(long)]
    pub(crate) client_cert: Option<PathBuf>,
    /// This client's private key (PEM), for mutual TLS.
    #[arg(long)]
    pub(crate) client_key: Option<PathBuf>,
    /// The server name its certificate is for, when it differs from the host.
    #[arg(long)]
    pub(crate) tls_domain: Option<String>,
}

/// Adds the bearer token to each call.
#[derive(Clone)]
pub(crate) struct Bearer(Option<MetadataValue<tonic::metadata::Ascii>>);

impl tonic::service::Interceptor for Bearer {
    fn call(
        &mut self,
        mut request: tonic::Request<()>,
    ) -> Result<tonic::Request<()>, tonic::Status> {
        if let Some(token) = &self.0 {
            request
                .metadata_mut()
                .insert("authorization", token.clone());
        }
        Ok(request)
    }
}

/// A connected client.
pub(crate) type Client = SkillServerClient<InterceptedService<Channel, Bearer>>;

impl ClientArgs {
    /// Connects as these options say.
    pub(crate) async fn connect(&self) -> Result<Client> {
        let tls = self.server.starts_with("https://") || self.ca_cert.is_some();
        let address = if self.server.contains("://") {
            self.server.clone()
        } else if tls {
            format!("https://{}", self.server)
        } else {
            format!("http://{}", self.server)
        };
        let mut endpoint = Endpoint::from_shared(address.clone())
            .with_context(|| format!("--server {address:?} is not a URL"))?
            .connect_timeout(Duration::from_secs(10));
        if tls {
            let mut config = ClientTlsConfig::new();
            if let Some(ca) = &self.ca_cert {
                let pem = std::fs::read(ca)
                    .with_context(|| format!("--ca-cert: reading {}", ca.display()))?;
                config = config.ca_certificate(Certificate::from_pem(pem));
            }
            match (&self.client_cert, &self.client_key) {
                (Some(cert), Some(key)) => {
                    let cert = std::fs::read(cert)
                        .with_context(|| format!("--client-cert: reading {}", cert.display()))?;
                    let key = std::fs::read(key)
                        .with_context(|| format!("--client-key: reading {}", key.display()))?;
                    config = config.identity(Identity::from_pem(cert, key));
                }
                (None, None) => {}
                _ => bail!("--client-cert and --client-key go together"),
            }
            if let Some(domain) = &self.tls_domain {
                config = config.domain_name(domain.clone());
            }
            endpoint = endpoint
                .tls_config(config)
                .context("the TLS settings (--ca-cert, --client-cert, --client-key)")?;
        }
        let channel = endpoint
            .connect()
            .await
            .with_context(|| format!("connecting to {address}"))?;
        let token = self
            .token
            .clone()
            .or_else(|| std::env::var(TOKEN_ENV).ok())
            .filter(|t| !t.is_empty());
        let token = token
            .map(|t| MetadataValue::try_from(format!("Bearer {t}")))
            .transpose()
            .context("--token: not a valid header value")?;
        Ok(SkillServerClient::with_interceptor(channel, Bearer(token))
            .max_decoding_message_size(cablebt::MAX_RESPONSE_BYTES))
    }
}

/// The running execution, else the newest one.
async fn pick_execution(client: &mut Client) -> Result<String> {
    let page = client
        .list_executions(v1::ListExecutionsRequest {
            page_size: 50,
            page_token: String::new(),
        })
        .await
        .context("ListExecutions")?
        .into_inner();
    let running = page.executions.iter().find(|e| {
        matches!(
            e.state(),
            v1::ExecutionState::Accepted
                | v1::ExecutionState::Executing
                | v1::ExecutionState::Canceling
        )
    });
    match running.or(page.executions.first()) {
        Some(e) => Ok(e.id.clone()),
        None => bail!("the server has no executions yet: start one, then watch it"),
    }
}

/// What the stream task tells the view.
enum Update {
    Event(Box<v1::ExecutionEvent>),
    Failed(String),
}

/// Runs `cablebt tree watch`.
pub(crate) fn watch(client: &ClientArgs, execution: Option<String>) -> Result<()> {
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    let (id, tree, updates) = runtime.block_on(async {
        let mut client = client.connect().await?;
        let id = match execution {
            Some(id) => id,
            None => pick_execution(&mut client).await?,
        };
        let tree = client
            .get_tree(v1::GetTreeRequest {
                execution_id: id.clone(),
            })
            .await
            .with_context(|| format!("GetTree of {id}"))?
            .into_inner()
            .tree
            .unwrap_or_default();
        let mut stream = client
            .watch_execution(v1::WatchExecutionRequest {
                execution_id: id.clone(),
                from_sequence: 0,
            })
            .await
            .with_context(|| format!("WatchExecution of {id}"))?
            .into_inner();
        let (sender, updates) = mpsc::channel();
        tokio::spawn(async move {
            loop {
                let update = match stream.message().await {
                    Ok(Some(event)) => Update::Event(Box::new(event)),
                    Ok(None) => return,
                    Err(status) => Update::Failed(format!("the event stream failed: {status}")),
                };
                let failed = matches!(update, Update::Failed(_));
                if sender.send(update).is_err() || failed {
                    return;
                }
            }
        });
        anyhow::Ok((id, tree, updates))
    })?;
    let model = WatchModel::new(&id, &tree);
    let terminal = ratatui::init();
    // The terminal is restored however the loop ends (ratatui's panic hook
    // restores it on a panic).
    let outcome = view(terminal, model, &updates);
    ratatui::restore();
    let model = outcome?;
    match &model.result {
        Some(r) => {
            println!(
                "execution {id}: {}{}{}",
                r.state().as_str_name(),
                match r.fault_code() {
                    v1::FaultCode::Unspecified => String::new(),
                    code => format!(" ({})", code.as_str_name()),
                },
                if r.failure_reason.is_empty() {
                    String::new()
                } else {
                    format!(": {}", r.failure_reason)
                }
            );
        }
        None => println!(
            "execution {id}: {} (still running)",
            model.state.as_str_name()
        ),
    }
    // The stream task may still be waiting on the server: do not wait for it.
    runtime.shutdown_background();
    Ok(())
}

/// The view's loop: draws, applies the events that came, reads keys.
fn view(
    mut terminal: ratatui::DefaultTerminal,
    mut model: WatchModel,
    updates: &mpsc::Receiver<Update>,
) -> Result<WatchModel> {
    let mut ended_at: Option<Instant> = None;
    loop {
        loop {
            match updates.try_recv() {
                Ok(Update::Event(event)) => model.apply(&event),
                Ok(Update::Failed(why)) => bail!(why),
                Err(mpsc::TryRecvError::Empty) => break,
                Err(mpsc::TryRecvError::Disconnected) => {
                    ended_at.get_or_insert_with(Instant::now);
                    break;
                }
            }
        }
        if model.result.is_some() {
            ended_at.get_or_insert_with(Instant::now);
        }
        terminal
            .draw(|frame| draw(frame, &model))
            .context("drawing")?;
        if ended_at.is_some_and(|t| t.elapsed() >= RESULT_HOLD) {
            return Ok(model);
        }
        if event::poll(REDRAW).context("reading the terminal")?
            && let Event::Key(key) = event::read().context("reading the terminal")?
            && key.kind == KeyEventKind::Press
        {
            let quit = matches!(key.code, KeyCode::Char('q') | KeyCode::Esc)
                || (key.code == KeyCode::Char('c')
                    && key.modifiers.contains(KeyModifiers::CONTROL));
            if quit {
                return Ok(model);
            }
        }
    }
}
