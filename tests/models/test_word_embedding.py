"""The sentence encoders' embedding from pretrained vectors: which rows are trained, which stay as
the vectors are, and that a word the corpus never wrote is embedded through its vector."""

import pytest
import torch

from m2l_l2m.errors import ConfigError
from m2l_l2m.models.word_embedding import PretrainedWordEmbedding, WordTable, embedding_table, word_embedding

# ids 0-1 training words without a vector, 2-3 training words with one, 4 a word only the vectors know
TABLE = WordTable(torch.tensor([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]),
                  torch.tensor([False, False, True, True, True]), trained=4)  # fmt: skip


def test_a_word_only_the_vectors_know_is_embedded_by_the_projection_of_its_vector():
    embed = PretrainedWordEmbedding(TABLE, 3)
    out = embed(torch.tensor([[4, 2, 3]]))
    assert out.shape == (1, 3, 3)
    torch.testing.assert_close(out[0, 0], embed.projection(torch.tensor([1.0, 1.0])))
    torch.testing.assert_close(out[0, 0], out[0, 1] + out[0, 2] - embed.projection.bias)  # linear in the vector


@pytest.mark.parametrize("mode, trained_rows", [("frozen", [0, 1]), ("fine_tuned", [0, 1, 2, 3])])
def test_the_rows_that_learn(mode, trained_rows):
    embed = PretrainedWordEmbedding(TABLE, 3, mode)
    torch.testing.assert_close(embed.own[2:].detach(), TABLE.vectors[2:4])  # fine-tuning starts at the vectors
    embed(torch.tensor([[0, 1, 2, 3, 4]])).sum().backward()
    assert embed.own.grad.abs().sum(-1).nonzero().flatten().tolist() == trained_rows
    assert "vectors" not in embed.state_dict() and "own" in embed.state_dict()  # rebuilt from the package


def test_without_a_table_the_embedding_is_learned_as_before_and_a_wrong_table_is_refused():
    assert isinstance(word_embedding(7, 3, None), torch.nn.Embedding)
    with pytest.raises(ValueError, match="the word table has 5 rows for a vocabulary of 7"):
        word_embedding(7, 3, TABLE)
    with pytest.raises(ConfigError, match="word_vectors_mode must be one of frozen, fine_tuned, hybrid, got .thawed."):
        PretrainedWordEmbedding(TABLE, 3, "thawed")


def test_hybrid_adds_a_learned_part_to_training_words_only_and_drops_it_in_training():
    torch.manual_seed(0)
    embed = PretrainedWordEmbedding(TABLE, 3, "hybrid", word_dropout=0.5).eval()
    frozen = PretrainedWordEmbedding(TABLE, 3, "frozen")
    frozen.load_state_dict({k: v for k, v in embed.state_dict().items() if not k.startswith("learned")})
    ids = torch.tensor([[2, 4]])
    out = embed(ids)
    torch.testing.assert_close(out[0, 0], frozen(ids)[0, 0] + embed.learned.weight[2])
    torch.testing.assert_close(out[0, 1], frozen(ids)[0, 1])  # a word only the vectors know: no learned part
    embed.train()
    many = embed(torch.full((1, 2000), 2))[0] - frozen(torch.tensor([[2]]))[0, 0]  # the learned part, dropped or x2
    dropped = many.abs().sum(-1) < 1e-6
    assert 0.4 < dropped.float().mean() < 0.6
    torch.testing.assert_close(many[~dropped][0], 2 * embed.learned.weight[2])


def test_a_search_s_table_of_every_id_drops_no_word_and_keeps_the_mode():
    embed = PretrainedWordEmbedding(TABLE, 3, "hybrid", word_dropout=0.5)
    embed.train()
    table = embedding_table(embed, 5)
    assert embed.training  # the mode is restored
    embed.eval()
    torch.testing.assert_close(table, embed(torch.arange(5)))
    learned = torch.nn.Embedding(5, 3)
    assert embedding_table(learned, 5) is learned.weight
