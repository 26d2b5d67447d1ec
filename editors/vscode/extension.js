// The dps extension: highlighting comes from the grammar in syntaxes/; this starts the
// language server, `dps lsp`, over stdio for .dps files (diagnostics, hover, go to
// definition, completion, formatting). Settings: `dps.path` (the binary), `dps.lsp.enable`.
//
// Needs `vscode-languageclient` (package.json): run `npm install` in this folder once before
// loading or packaging the extension. Without it, highlighting still works.
'use strict';

const vscode = require('vscode');

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration('dps');
  if (!config.get('lsp.enable', true)) {
    return;
  }
  let LanguageClient;
  try {
    ({ LanguageClient } = require('vscode-languageclient/node'));
  } catch (e) {
    vscode.window.showWarningMessage(
      'dps: run `npm install` in the extension folder to enable the language server (highlighting works without it).'
    );
    return;
  }
  const command = config.get('path', 'dps') || 'dps';
  const server = { command, args: ['lsp'] };
  client = new LanguageClient(
    'dps',
    'dps language server',
    { run: server, debug: server },
    {
      documentSelector: [
        { scheme: 'file', language: 'dps' },
        { scheme: 'untitled', language: 'dps' },
      ],
    }
  );
  context.subscriptions.push({ dispose: () => client && client.stop() });
  client.start().catch((e) => {
    vscode.window.showErrorMessage(`dps: could not start \`${command} lsp\`: ${e.message || e}`);
  });
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
